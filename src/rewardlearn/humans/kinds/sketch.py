"""Queries drawn in characters for the terminal: Driver trajectories and grid paths."""

from __future__ import annotations

import numpy as np

__all__ = ["LETTERS", "numbers", "sketch_driver", "sketch_grid"]

LETTERS = "ABCDEFGH"
"""The letters options are shown by."""


def numbers(text: str) -> list[int]:
    """The whole numbers typed in ``text`` (spaces or commas between), else ValueError."""
    try:
        return [int(word) for word in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"expected numbers, got {text!r}") from None


def sketch_driver(domain, options) -> list[str]:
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


def sketch_grid(domain, cells, *, start: int | None = None) -> list[str]:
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
