"""Speed-up of a sweep's CPU-bound cells from 1 to 2 Ray workers, and Ray's per-task overhead.

Run: python benchmarks/sweep_scaling.py [--cells N] [--noops N]

Three figures, each printed beside its target:

- the wall time of N CPU-bound cells (``irl``: max margin planning on FeatureGrid-8x8-v0
  with 1, 2 and 4 demonstrations, about half a second each here) run serially in this
  process, on a local Ray instance with 1 worker and with 2 workers; target: 2 workers
  close to 2x faster than 1 (CPU-bound cells on 2 cores; the machine is shared, so the
  figure is what it gave when run);
- the per-cell overhead of the engine: tiny no-op cells through ``run_sweep`` on Ray (a task
  out, rows back, the driver writing the cell's Parquet file) against the same cells run
  serially (which writes the same files), the same with the workers writing the files
  (``store_on="workers"``), and a bare Ray task's round trip; target well
  under 50 ms per cell, so that cells of a second or more keep the workers busy;
- Ray's start-up (``ray.init`` with 1 and 2 CPUs), paid once per sweep.

Every Ray figure is taken after warming the workers (a task on each), so the workers'
process start is counted in the start-up, not in the cells.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from rewardlearn.sweep.config import parse_config
from rewardlearn.sweep.experiments import Parameter, register_experiment
from rewardlearn.sweep.runner import run_sweep


def noop(seed: int, *, k: int) -> list[dict]:
    return [{"step": 0, "value": float(seed + k)}]


def nothing(x):
    return x


register_experiment("noop", noop, {"k": Parameter(0)}, "a cell that does nothing")


def irl_config(out: Path, cells: int):
    return parse_config({
        "sweep": {"experiment": "irl", "seeds": cells, "out": str(out)},
        "parameters": {"method": "mmp", "env": "FeatureGrid-8x8-v0", "demos": 4},
    })  # fmt: skip


def noop_config(out: Path, cells: int):
    return parse_config({"sweep": {"experiment": "noop", "seeds": cells, "out": str(out)}})


def timed_sweep(config, **options) -> float:
    start = time.perf_counter()
    report = run_sweep(config, **options)
    seconds = time.perf_counter() - start
    assert report.complete and not report.failed, report
    return seconds


def on_ray(cpus: int, folder: Path, cells: int, noops: int) -> dict:
    import ray

    start = time.perf_counter()
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False,
             configure_logging=False)  # fmt: skip
    task = ray.remote(num_cpus=1)(nothing)
    ray.get([task.remote(i) for i in range(4 * cpus)])  # start every worker
    figures = {"start": time.perf_counter() - start}
    try:
        figures["irl"] = timed_sweep(irl_config(folder / f"irl-{cpus}", cells), engine="ray")
        if cpus == 2:
            figures["noop"] = timed_sweep(noop_config(folder / "noop-ray", noops), engine="ray")
            config = noop_config(folder / "noop-workers", noops)
            figures["noop-workers"] = timed_sweep(config, engine="ray", store_on="workers")
            begin = time.perf_counter()
            ray.get([task.remote(i) for i in range(noops)])
            figures["bare"] = time.perf_counter() - begin
    finally:
        ray.shutdown()
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=12, help="CPU-bound cells")
    parser.add_argument("--noops", type=int, default=200, help="no-op cells")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        serial = timed_sweep(irl_config(folder / "irl-serial", arguments.cells))
        serial_noop = timed_sweep(noop_config(folder / "noop-serial", arguments.noops))
        one = on_ray(1, folder, arguments.cells, arguments.noops)
        two = on_ray(2, folder, arguments.cells, arguments.noops)
    n, m = arguments.cells, arguments.noops
    print(f"CPU-bound cells: {n} irl cells (mmp, FeatureGrid-8x8-v0, 1/2/4 demonstrations)")
    print(f"  serial, this process   {serial:7.2f} s  ({serial / n:.3f} s per cell)")
    print(f"  Ray, 1 worker          {one['irl']:7.2f} s  ({one['irl'] / n:.3f} s per cell)")
    print(f"  Ray, 2 workers         {two['irl']:7.2f} s  ({two['irl'] / n:.3f} s per cell)")
    print(f"  speed-up 1 -> 2 workers {one['irl'] / two['irl']:6.2f}x   (target: close to 2x)")
    print(f"  speed-up serial -> 2    {serial / two['irl']:6.2f}x")
    per_cell = (two["noop"] - serial_noop) / m
    print(f"engine overhead: {m} no-op cells")
    print(f"  serial (store only)    {1e3 * serial_noop / m:7.2f} ms per cell")
    print(f"  Ray, 2 workers         {1e3 * two['noop'] / m:7.2f} ms per cell  "
          f"(+{1e3 * per_cell:.2f} ms over serial; target < 50 ms)")  # fmt: skip
    print(f"  Ray, workers write     {1e3 * two['noop-workers'] / m:7.2f} ms per cell  "
          "(store_on='workers')")  # fmt: skip
    print(f"  bare Ray task          {1e3 * two['bare'] / m:7.2f} ms per task (round trip)")
    print(f"Ray start-up: {one['start']:.1f} s (1 CPU), {two['start']:.1f} s (2 CPUs), "
          "once per sweep")  # fmt: skip


if __name__ == "__main__":
    main()
