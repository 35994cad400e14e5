"""The terminal front end of a session (``rewardlearn ask``): queries as text, answers typed.

``render(state, domain)`` draws the pending query in characters (Driver trajectories as a
top-down sketch, grid paths on the grid) and ``parse(text, query)`` turns what was typed
into the answer :meth:`rewardlearn.humans.SessionManager.answer` takes. The answers go
through the same checks and the same store as the web page's.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HELP", "parse", "render", "render_estimate"]

LETTERS = "ABCDEFGH"
_MOVES = {"u": "up", "d": "down", "l": "left", "r": "right", "x": "stay"}

HELP = {
    "comparison": "a = A is better, b = B is better, e = about equal, s = skip",
    "choice": "the number of the best option (1, 2, ...), or s to skip",
    "ranking": "the option numbers from best to worst, e.g. '2 1 3', or s to skip",
    "critique": "the numbers of the bad steps, e.g. '3 4' (nothing: all good), or s to skip",
    "estop": "the step at which you would stop the robot (nothing: let it run), or s to skip",
    "demonstration": "your moves: u(p) d(own) l(eft) r(ight) x (stay), e.g. 'rrdd', or s",
}
"""What to type for each kind of query."""


def _sketch_driver(domain, options) -> list[str]:
    """Top-down sketch: lanes as ``:``, road edges as ``|``, each trajectory by its letter."""
    width, height = 31, 14
    states = [np.asarray(option["states"]) for option in options]
    ys = np.concatenate([s[:, 1] for s in states])
    low, high = float(ys.min()), float(ys.max())
    span = max(high - low, 1e-6)
    canvas = [[" "] * width for _ in range(height)]

    def column(x: float) -> int:
        return round((x + 0.5) * (width - 1))

    for x, mark in ((-0.255, "|"), (0.255, "|"), (-0.085, ":"), (0.085, ":")):
        for row in canvas:
            row[column(x)] = mark
    other = np.asarray(domain.describe()["other_car"])
    tracks = [(other, "o")] + [(s[:, :2], LETTERS[i].lower()) for i, s in enumerate(states)]
    for points, mark in tracks:
        for x, y in points[:, :2]:
            c = column(x)
            r = height - 1 - round((y - low) / span * (height - 1))
            if 0 <= c < width and 0 <= r < height:
                canvas[r][c] = mark
    return ["".join(row) for row in canvas] + ["(o: the other car; up the page is forward)"]


def _sketch_grid(domain, cells, *, start: int | None = None) -> list[str]:
    """The grid with each cell's colour number, and the path's steps as ``[n]``."""
    rows, cols = domain.mdp.grid_shape
    colours = np.argmax(domain.mdp.features, axis=1)
    marks = {}
    for step, cell in enumerate(cells):
        marks.setdefault(int(cell), step + 1)
    lines = []
    for r in range(rows):
        line = []
        for c in range(cols):
            cell = r * cols + c
            if cell == start:
                line.append(" (S) ")
            elif cell in marks:
                line.append(f"[{marks[cell]:>2}]".ljust(5))
            else:
                line.append(f"  {colours[cell]}  ")
        lines.append("".join(line))
    return [*lines, "(numbers: colour of each cell; [n]: the path's n-th step)"]


def render(state: dict, domain) -> str:
    """The pending query of a session state as text (or the closing message)."""
    query = state["query"]
    header = f"Question {state['answered'] + state['skipped'] + 1} of {state['total']}"
    if query is None:
        return "All questions are answered. Thank you!"
    kind = query["kind"]
    lines = [header]
    if kind in ("comparison", "choice", "ranking"):
        lines.append({"comparison": "Which is better?", "choice": "Which is best?",
                      "ranking": "Rank them, best first."}[kind])  # fmt: skip
        for i, text in enumerate(query["texts"]):
            lines.append(f"  {LETTERS[i]} ({i + 1}): {text}")
        if domain.describe()["kind"] == "driver":
            lines.extend(_sketch_driver(domain, query["options"]))
        elif domain.describe()["kind"] == "grid":
            for i, option in enumerate(query["options"]):
                lines.append(f"{LETTERS[i]}:")
                lines.extend(_sketch_grid(domain, option["cells"]))
    elif kind == "demonstration":
        lines.append(f"Show the path you want from (S), at most {query['horizon']} moves.")
        lines.extend(_sketch_grid(domain, [], start=query["start"]))
    else:
        lines.append("Which steps went wrong?" if kind == "critique" else
                     "At which step would you stop the robot?")  # fmt: skip
        lines.extend(_sketch_grid(domain, query["trajectory"]["cells"]))
    lines.append(f"Type {HELP[kind]}.")
    return "\n".join(lines)


def render_estimate(state: dict) -> str:
    """The estimate as one line per feature: mean and 95% interval."""
    estimate = state["estimate"]
    return "\n".join(
        f"  {name:>18}: {mean:+.2f}  [{low:+.2f}, {high:+.2f}]"
        for name, mean, low, high in zip(
            state["features"], estimate["mean"], estimate["low"], estimate["high"], strict=True
        )
    )


def _numbers(text: str) -> list[int]:
    try:
        return [int(word) for word in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"expected numbers, got {text!r}") from None


def parse(text: str, query: dict, domain=None) -> dict:
    """The answer typed as ``text`` to ``query`` (a state's ``"query"``).

    Raises:
        ValueError: With what to type instead, for text that is not an answer.
    """
    text = text.strip().lower()
    kind = query["kind"]
    if text in ("s", "skip"):
        return {"skip": True}
    if kind == "comparison":
        answers = {"a": 0, "b": 1, "e": "equal", "=": "equal", "equal": "equal"}
        if text not in answers:
            raise ValueError(f"type {HELP[kind]}")
        return {"choice": answers[text]}
    if kind == "choice":
        numbers = _numbers(text)
        if len(numbers) != 1:
            raise ValueError(f"type {HELP[kind]}")
        return {"choice": numbers[0] - 1}
    if kind == "ranking":
        return {"order": [n - 1 for n in _numbers(text)]}
    if kind == "critique":
        return {"bad": [n - 1 for n in _numbers(text)]}
    if kind == "estop":
        numbers = _numbers(text)
        if len(numbers) > 1:
            raise ValueError(f"type {HELP[kind]}")
        return {"stop": numbers[0] - 1 if numbers else None}
    moves = text.replace(" ", "")
    if not moves or any(move not in _MOVES for move in moves):
        raise ValueError(f"type {HELP[kind]}")
    cols = domain.mdp.grid_shape[1]
    offsets = {"u": -cols, "d": cols, "l": -1, "r": 1, "x": 0}
    path = [query["start"]]
    for move in moves:
        here = path[-1]
        there = here + offsets[move]
        if move in "lr" and there // cols != here // cols:
            there = -1  # off the grid sideways; the session names the bad step
        path.append(there)
    return {"path": path}
