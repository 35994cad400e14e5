"""The terminal front end of a session (``rewardlearn ask``): queries as text, answers typed.

``render(state, domain)`` draws the pending query in characters (Driver trajectories as a
top-down sketch, grid paths on the grid) and ``parse(text, query)`` turns what was typed
into the answer :meth:`rewardlearn.humans.SessionManager.answer` takes. The answers go
through the same checks and the same store as the web page's; each query kind
(:mod:`rewardlearn.humans.kinds`) draws and reads its own.
"""

from __future__ import annotations

from collections.abc import Mapping

from rewardlearn.humans.kinds import KINDS, get_kind
from rewardlearn.humans.kinds.sketch import LETTERS

__all__ = ["HELP", "LETTERS", "parse", "render", "render_estimate"]


class _Help(Mapping):
    """What to type for each kind of query, read from the registry."""

    def __getitem__(self, name: str) -> str:
        if name not in KINDS:
            raise KeyError(name)
        return KINDS[name].help

    def __iter__(self):
        return iter(KINDS)

    def __len__(self) -> int:
        return len(KINDS)


HELP = _Help()
"""What to type for each kind of query."""


def render(state: dict, domain) -> str:
    """The pending query of a session state as text (or the closing message)."""
    query = state["query"]
    skipped = state["skipped"]
    header = f"Question {state['answered'] + 1} of {state['total']}"
    if skipped:
        header += f" ({skipped} skipped)"
    if query is None:
        return "All questions are answered. Thank you!"
    kind = get_kind(query["kind"])
    undo = "; u undoes your last answer" if state.get("can_undo") else ""
    return "\n".join([header, *kind.render(query, domain), f"Type {kind.help}{undo}."])


def render_estimate(state: dict) -> str:
    """The estimate as one line per feature: mean and 95% interval."""
    estimate = state["estimate"]
    return "\n".join(
        f"  {name:>18}: {mean:+.2f}  [{low:+.2f}, {high:+.2f}]"
        for name, mean, low, high in zip(
            state["features"], estimate["mean"], estimate["low"], estimate["high"], strict=True
        )
    )


def parse(text: str, query: dict, domain=None) -> dict:
    """The answer typed as ``text`` to ``query`` (a state's ``"query"``).

    Raises:
        ValueError: With what to type instead, for text that is not an answer.
    """
    typed = text.strip()
    text = typed.lower()
    kind = get_kind(query["kind"])
    if text in ("s", "skip"):
        return {"skip": True}
    return kind.parse(typed if kind.keeps_case else text, query, domain)
