"""Fuzz tests of rl.envs, rl.data: every input gives a valid result or a named error."""

from fuzz_tests import make_tests

globals().update(make_tests("envs", "data"))
