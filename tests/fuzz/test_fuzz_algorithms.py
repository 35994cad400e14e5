"""Fuzz tests of rl.algorithms: every input gives a valid result or a named error."""

from fuzz_tests import make_tests

globals().update(make_tests("algorithms"))
