"""``usdrake faults``: run the fault matrix (controller + driver over memq://) and print it."""

from __future__ import annotations

import argparse
import time

from usdrake.scenario import load_scenario

HELP = "Run the sensor/bus/command fault matrix against the safety supervisor; print a table."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", help="scenario YAML (defaults: paper Table 1)")
    p.add_argument(
        "--set", action="append", default=[], metavar="FIELD=VALUE", help="override a field"
    )
    p.add_argument("--case", action="append", help="run only these cases (name or kind)")
    p.add_argument("--why", action="store_true", help="also print what each case injects")


def run(args: argparse.Namespace) -> int:
    from usdrake.hardware.faults import FAULT_CASES
    from usdrake.hardware.matrix import format_matrix, run_matrix

    scenario = load_scenario(args.scenario, args.set)
    cases = FAULT_CASES
    if args.case:
        cases = tuple(c for c in FAULT_CASES if c.name in args.case or c.faults.kind in args.case)
    start = time.perf_counter()
    rows = run_matrix(scenario, cases)
    print(format_matrix(rows))
    if args.why:
        for row in rows:
            print(f"  {row.case.name}: {row.case.why}")
    bad = [r.case.name for r in rows if not (r.as_expected and r.below_limit)]
    print(
        f"{len(rows)} cases in {time.perf_counter() - start:.1f} s; "
        + ("all as expected, none reached the force limit" if not bad else f"FAILED: {bad}")
    )
    return 1 if bad else 0
