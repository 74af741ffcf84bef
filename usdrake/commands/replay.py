"""``usdrake replay LOG``: feed a recorded F/T + state stream through the controller."""

from __future__ import annotations

import argparse

HELP = "Replay a recorded LCM log through the controller offline (deterministic); print metrics."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", help="LCM log file (usdrake driver --record / run_cosim(record=))")
    p.add_argument("--scenario", help="controller scenario YAML (default: LOG.scenario.yaml)")
    p.add_argument(
        "--set", action="append", default=[], metavar="FIELD=VALUE", help="override a field"
    )


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from usdrake.hardware.replay import replay, scenario_sidecar
    from usdrake.scenario import load_scenario

    if not Path(args.log).exists():
        raise FileNotFoundError(args.log)
    path = args.scenario
    if path is None and scenario_sidecar(args.log).exists():
        path = scenario_sidecar(args.log)
    scenario = load_scenario(path, args.set)
    result = replay(args.log, scenario)
    m = result.metrics
    print(f"replayed {args.log}: {len(result.t)} ticks, {len(result.f_c)} F/T samples")
    if "mse" in m:
        print(
            f"measured force MSE {m['mse']:.4f} N^2 (steady {m['mse_steady']:.4f} N^2), "
            f"peak overshoot {m['peak_overshoot']:.3f} N"
        )
    print(
        f"supervisor: first trip {','.join(result.first_trips) or '-'}, "
        f"latched {','.join(result.trips) or '-'}"
    )
    n_rec, n_rep = m["n_commands"]
    print(
        f"commands: {n_rep} replayed vs {n_rec} recorded, max |x_d difference| "
        f"{m['max_command_error']:.3e} m"
    )
    return 0
