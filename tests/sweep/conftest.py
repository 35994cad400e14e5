import pytest
from sweep_helpers import small_sweep

from rewardlearn.sweep.config import parse_config
from rewardlearn.sweep.runner import run_sweep
from rewardlearn.sweep.store import load_results


@pytest.fixture(scope="session")
def serial_results(tmp_path_factory):
    """The small sweep run serially: its config and results table."""
    config = parse_config(small_sweep(tmp_path_factory.mktemp("serial")))
    report = run_sweep(config)
    assert report.complete and not report.failed
    return config, load_results(config.out)
