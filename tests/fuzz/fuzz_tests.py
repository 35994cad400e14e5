"""Builds one hypothesis test per fuzz spec of the given layers."""

from __future__ import annotations

import pytest
from fuzz_outcomes import assert_case
from hypothesis import HealthCheck, Phase, given, settings
from strategies import available, cases, layer_specs

SCALE = 1.0
"""Multiplies every spec's number of examples."""


def make_tests(*layers: str) -> dict:
    """``{test name: test function}`` for every spec of ``layers``."""
    tests = {}
    for layer in layers:
        for s in layer_specs(layer):
            tests[f"test_fuzz_{s.name.replace('.', '_')}"] = _test(s)
    return tests


def _test(s):
    @settings(
        max_examples=max(1, int(s.examples * SCALE)), deadline=None, derandomize=True,
        database=None, suppress_health_check=list(HealthCheck), phases=(Phase.generate,),
    )  # fmt: skip
    @given(cases(s))
    def test(case):
        assert_case(case)

    def run():
        if not available(s):
            pytest.fail(f"{s.name} is missing from rewardlearn: a public name was removed")
        test()

    run.__name__ = f"test_fuzz_{s.name.replace('.', '_')}"
    run.__doc__ = f"Every input to {s.name} gives a valid result or an error naming it."
    return run
