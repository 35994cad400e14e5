"""Census of how public callables answer adversarial arguments; prints one table.

Run: python benchmarks/fuzz_census.py [--examples N] [--detail] [--layer NAME ...]

Draws N distinct inputs per callable (default 150) from the fuzz suite's generators
(tests/fuzz: the same specs, arguments and bad values, deterministically) and sorts every
outcome into: a valid result; a ValueError/TypeError naming the perturbed argument; one not
naming it; another exception type (a hang past the time limit counts here); NaN or inf in
a result; a silent cast (an invalid input accepted); an error on a valid input. Uses the
rewardlearn that ``import rewardlearn`` finds, so ``PYTHONPATH=<checkout>/src`` measures
another checkout; callables that checkout lacks are skipped.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "fuzz"))

import fuzz_specs  # noqa: F401  (registers the specs)
from fuzz_outcomes import OUTCOMES, case_outcome
from hypothesis import HealthCheck, Phase, given, settings
from strategies import SPECS, available, cases

import rewardlearn

SHORT = {
    "valid result": "valid",
    "clean error naming the argument": "named",
    "ValueError/TypeError not naming it": "unnamed",
    "other exception type": "other",
    "NaN or inf in result": "nonfinite",
    "silent cast (invalid input accepted)": "cast",
    "error on a valid input": "rejected",
}


def census(spec, n: int, timeout: float) -> tuple[collections.Counter, int, list]:
    counts, seen, examples = collections.Counter(), set(), []

    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              phases=(Phase.generate,), suppress_health_check=list(HealthCheck))  # fmt: skip
    @given(cases(spec))
    def record(case):
        key = repr(case) + repr(sorted(case.kwargs, key=str))
        if key in seen:
            return
        seen.add(key)
        outcome, detail = case_outcome(case, timeout=timeout)
        counts[outcome] += 1
        if outcome not in ("valid result", "clean error naming the argument"):
            examples.append((outcome, repr(case), detail[:160]))

    record()
    return counts, len(seen), examples


def table(rows: dict[str, collections.Counter], totals: dict[str, int]) -> str:
    header = f"{'layer':<18}{'inputs':>8}" + "".join(f"{SHORT[o]:>11}" for o in OUTCOMES)
    lines = [header, "-" * len(header)]
    grand = collections.Counter()
    for name, counts in rows.items():
        grand.update(counts)
        cells = "".join(f"{counts[o]:>11}" for o in OUTCOMES)
        lines.append(f"{name:<18}{totals[name]:>8}{cells}")
    lines.append("-" * len(header))
    cells = "".join(f"{grand[o]:>11}" for o in OUTCOMES)
    lines.append(f"{'total':<18}{sum(totals.values()):>8}{cells}")
    share = sum(grand[o] for o in OUTCOMES[:2]) / max(1, sum(grand.values()))
    lines.append(f"meeting the standard (valid or named error): {share:.1%}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=150, help="inputs per callable")
    parser.add_argument("--timeout", type=float, default=8.0, help="seconds per call")
    parser.add_argument("--layer", nargs="*", help="only these layers")
    parser.add_argument("--detail", action="store_true", help="per callable, with failures")
    args = parser.parse_args()
    print(f"rewardlearn from {Path(rewardlearn.__file__).resolve().parent}")
    start = time.perf_counter()
    rows: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    totals: dict[str, int] = collections.Counter()
    per_callable, skipped = {}, []
    for spec in SPECS.values():
        if args.layer and spec.layer not in args.layer:
            continue
        if not available(spec):
            skipped.append(spec.name)
            continue
        try:
            counts, n, examples = census(spec, args.examples, args.timeout)
        except Exception as error:  # a world this checkout cannot build
            skipped.append(f"{spec.name} ({type(error).__name__}: {str(error)[:80]})")
            continue
        rows[spec.layer].update(counts)
        totals[spec.layer] += n
        per_callable[spec.name] = (counts, n, examples)
    if args.detail:
        for name, (counts, n, examples) in per_callable.items():
            summary = ", ".join(f"{SHORT[o]} {counts[o]}" for o in OUTCOMES if counts[o])
            print(f"\n{name}: {n} inputs: {summary}")
            for outcome, case, detail in examples[:5]:
                print(f"    {SHORT[outcome]}: {case}: {detail}")
    print()
    print(table(dict(rows), totals))
    print(f"callables: {len(per_callable)}; skipped: {', '.join(skipped) or 'none'}")
    print(f"time: {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
