"""Fuzz tests of rl.inference, rl.active: every input gives a valid result or a named error."""

from fuzz_tests import make_tests

globals().update(make_tests("inference", "active"))
