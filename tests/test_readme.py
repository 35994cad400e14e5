"""The README's quick-start code runs as written and prints what it promises."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parent.parent / "README.md"


def test_quick_start_runs():
    text = README.read_text(encoding="utf-8")
    code = re.search(r"## Quick start\n\n```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, str(README), "exec"), namespace)
    assert namespace["soft"].policy.shape == (500, 64, 5)
    occupancy = namespace["rl"].planning.occupancy(namespace["mdp"], namespace["soft"].policy)
    np.testing.assert_allclose(occupancy.state.sum(axis=1), 20.0, rtol=1e-9)
