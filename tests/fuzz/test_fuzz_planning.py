"""Fuzz tests of rl.planning, rl.metrics, rl.teaching: valid results or named errors."""

from fuzz_tests import make_tests

globals().update(make_tests("planning", "metrics", "teaching"))
