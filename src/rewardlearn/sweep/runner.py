"""Running a sweep's cells: one after another here, or as Ray tasks on many cores or machines.

Both runners skip the cells whose results file exists
(:func:`rewardlearn.sweep.store.finished_cells`), run the rest and write each cell's rows
the moment it finishes (:func:`rewardlearn.sweep.store.write_cell`), so rerunning the same
command after an interrupt or a crash finishes what is left and never runs a finished cell
again.

The Ray runner sends each cell (its experiment's function, parameters and seed) as a Ray
Core remote task (Moritz et al., OSDI 2018) and writes the rows that come back in the
driver, so workers need no shared disk. A worker that dies is retried by Ray (``max_retries``
times); a cell that still fails, or raises, is reported and left for the next run. At most
``max_in_flight`` tasks are outstanding at once, which bounds the driver's memory on big
sweeps.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

from rewardlearn.sweep.config import Cell, SweepConfig
from rewardlearn.sweep.experiments import get_experiment
from rewardlearn.sweep.store import finished_cells, require_pyarrow, write_cell

__all__ = ["RAY_HINT", "SweepReport", "pending_cells", "require_ray", "run_cell", "run_sweep"]

RAY_HINT = "running on Ray needs the 'ray' extra: pip install 'rewardlearn[ray]'"


def require_ray():
    """The ``ray`` module, or an ImportError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ImportError(RAY_HINT) from None
    return ray


@dataclass
class SweepReport:
    """What one call of :func:`run_sweep` did.

    Attributes:
        total: Cells in the sweep.
        skipped: Cells already finished before this call.
        ran: Cells finished by this call.
        failed: Cell id to the error (last lines of its traceback) of cells that failed.
        left: Cells neither finished nor failed (those beyond ``limit``).
        seconds: Wall-clock time of the call.
    """

    total: int
    skipped: int
    ran: int = 0
    failed: dict = field(default_factory=dict)
    left: int = 0
    seconds: float = 0.0

    @property
    def complete(self) -> bool:
        """Whether every cell of the sweep now has its results."""
        return self.skipped + self.ran == self.total


def run_cell(run: Callable[..., list[dict]], parameters: dict, seed: int) -> list[dict]:
    """Run one cell's experiment function: ``run(seed, **parameters)``.

    Raises:
        TypeError: If ``run`` is not callable or ``parameters`` not a dict.
    """
    if not callable(run):
        raise TypeError(f"run: expected a callable, got {type(run).__name__}")
    if not isinstance(parameters, dict):
        raise TypeError(f"parameters: expected a dict, got {type(parameters).__name__}")
    return run(seed, **parameters)


def pending_cells(config: SweepConfig) -> list[Cell]:
    """The sweep's cells that have no results file yet, in the sweep's order."""
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected a SweepConfig, got {type(config).__name__}")
    done = finished_cells(config.out)
    return [cell for cell in config.cells() if cell.id not in done]


def _message(error: BaseException) -> str:
    lines = traceback.format_exception_only(type(error), error)
    return " ".join(" ".join(lines).split())[-2000:]


def _check_options(engine, limit, max_retries, max_in_flight, progress, address, num_cpus):
    if engine not in ("serial", "ray"):
        raise ValueError(f"engine: expected 'serial' or 'ray', got {engine!r}")
    counts = {"limit": (limit, 0), "max_retries": (max_retries, 0),
              "max_in_flight": (max_in_flight, 1), "num_cpus": (num_cpus, 1)}  # fmt: skip
    for name, (value, low) in counts.items():
        if value is None and name != "max_retries":
            continue
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{name}: expected an int, got {type(value).__name__}")
        if value < low:
            raise ValueError(f"{name}: expected at least {low}, got {value}")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected None or progress(done, total), got "
                        f"{type(progress).__name__}")  # fmt: skip
    if address is not None and not isinstance(address, str):
        raise TypeError(f"address: expected a string such as 'ray://host:10001' or 'auto', "
                        f"got {type(address).__name__}")  # fmt: skip
    if address is not None and num_cpus is not None:
        raise ValueError("num_cpus: a cluster joined with address= has its own CPUs")


def run_sweep(
    config: SweepConfig,
    *,
    engine: str = "serial",
    address: str | None = None,
    num_cpus: int | None = None,
    limit: int | None = None,
    max_retries: int = 3,
    max_in_flight: int | None = None,
    store_on: str = "driver",
    progress: Callable[[int, int], None] | None = None,
) -> SweepReport:
    """Run every cell of ``config`` that has no results yet, and store each one's rows.

    Args:
        config: The :class:`~rewardlearn.sweep.config.SweepConfig`.
        engine: ``"serial"`` (in this process, in order) or ``"ray"`` (Ray tasks).
        address: Ray only: None starts a local Ray instance (``ray.init()``) unless one is
            running in this process already; ``"auto"`` or ``"ray://HOST:10001"`` joins a
            cluster.
        num_cpus: Ray only: CPUs of the local instance it starts (default: all).
        limit: Run at most this many cells now (None: all); the rest wait for a rerun.
        max_retries: Ray only: times a task whose worker died is run again.
        max_in_flight: Ray only: most tasks outstanding (default: 4 per cluster CPU).
        store_on: Ray only: ``"driver"`` (rows come back and the driver writes each
            cell's file; workers need no shared disk) or ``"workers"`` (each task writes
            its own cell's file, so ``config.out`` must be storage every node shares; the
            driver then only counts, which lifts its ~20 ms per cell write off the
            critical path of big clusters).
        progress: None, or ``progress(done, total)`` after every cell of this call.

    Returns:
        A :class:`SweepReport`.

    Raises:
        TypeError, ValueError: Naming the argument at fault.
        ImportError: If pyarrow, or Ray for ``engine="ray"``, is not installed; the
            message says ``pip install 'rewardlearn[ray]'``.
    """
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected a SweepConfig, got {type(config).__name__}")
    _check_options(engine, limit, max_retries, max_in_flight, progress, address, num_cpus)
    if store_on not in ("driver", "workers"):
        raise ValueError(f"store_on: expected 'driver' or 'workers', got {store_on!r}")
    require_pyarrow()
    ray = require_ray() if engine == "ray" else None
    start = time.perf_counter()
    todo = pending_cells(config)
    total = len(config.cells())
    report = SweepReport(total=total, skipped=total - len(todo))
    if limit is not None:
        report.left, todo = max(len(todo) - limit, 0), todo[:limit]
    run = get_experiment(config.experiment).run
    settings = {"sweep": config.source, "engine": engine}

    def finished(cell: Cell, rows=None, error=None) -> None:
        if error is None and rows is None:  # stored by the worker
            report.ran += 1
        elif error is None:
            try:
                write_cell(config.out, cell, rows, settings)
                report.ran += 1
            except (TypeError, ValueError) as fault:
                error = fault
        if error is not None:
            report.failed[cell.id] = _message(error)
        if progress is not None:
            progress(report.ran + len(report.failed), len(todo))

    if engine == "serial":
        for cell in todo:
            try:
                rows = run_cell(run, cell.parameters, cell.seed)
            except Exception as error:  # a failing cell is reported, the others still run
                finished(cell, error=error)
            else:
                finished(cell, rows)
    else:
        store = (config.out, settings) if store_on == "workers" else None
        options = (address, num_cpus, max_retries, max_in_flight, store)
        _run_on_ray(ray, todo, run, finished, *options)
    report.seconds = time.perf_counter() - start
    return report


def _run_and_store(run, cell: Cell, store) -> None:
    """Run a cell in a worker and write its file there (``store_on="workers"``)."""
    out, settings = store
    write_cell(out, cell, run_cell(run, cell.parameters, cell.seed), settings)


def _run_on_ray(ray, todo, run, finished, address, num_cpus, max_retries, max_in_flight, store):
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, num_cpus=num_cpus, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)  # fmt: skip
    try:
        if max_in_flight is None:
            max_in_flight = 4 * max(int(ray.cluster_resources().get("CPU", 1)), 1)
        options = {"num_cpus": 1, "max_retries": max_retries, "retry_exceptions": False}
        task = ray.remote(**options)(run_cell if store is None else _run_and_store)
        run_ref = ray.put(run)
        waiting = list(reversed(todo))
        flying: dict = {}
        while waiting or flying:
            while waiting and len(flying) < max_in_flight:
                cell = waiting.pop()
                arguments = (cell.parameters, cell.seed) if store is None else (cell, store)
                flying[task.remote(run_ref, *arguments)] = cell
            done, _ = ray.wait(list(flying), num_returns=1)
            cell = flying.pop(done[0])
            try:
                rows = ray.get(done[0])
            except ray.exceptions.RayError as error:  # raised in the cell, or workers lost
                finished(cell, error=getattr(error, "cause", None) or error)
            else:
                finished(cell, rows)
    finally:
        if started:
            ray.shutdown()
