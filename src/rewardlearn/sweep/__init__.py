"""Experiment sweeps: a TOML grid of cells run serially or as Ray tasks, stored resumably.

:mod:`~rewardlearn.sweep.config` reads a sweep file into cells (experiment, parameters,
seed); :mod:`~rewardlearn.sweep.experiments` holds the registry of runnable experiments;
:mod:`~rewardlearn.sweep.runner` runs the cells that have no results yet, here or on Ray;
:mod:`~rewardlearn.sweep.store` writes one Parquet file per cell, atomically;
:mod:`~rewardlearn.sweep.summary` gives means, t intervals and interquartile means over
seeds, and plots; :mod:`~rewardlearn.sweep.parallel` runs posteriors and rollouts per seed
as Ray tasks, equal to their serial path. Ray and pyarrow are imported only when used.
"""

from rewardlearn.sweep import parallel
from rewardlearn.sweep.config import Cell, SweepConfig, load_config, parse_config
from rewardlearn.sweep.experiments import (
    Parameter,
    experiments,
    get_experiment,
    register_experiment,
)
from rewardlearn.sweep.runner import SweepReport, run_sweep
from rewardlearn.sweep.store import load_results
from rewardlearn.sweep.summary import plot_metric, summarise, write_summary_csv

__all__ = [
    "Cell",
    "Parameter",
    "SweepConfig",
    "SweepReport",
    "experiments",
    "get_experiment",
    "load_config",
    "load_results",
    "parallel",
    "parse_config",
    "plot_metric",
    "register_experiment",
    "run_sweep",
    "summarise",
    "write_summary_csv",
]
