"""``usdrake driver``: a simulated robot driver behind the LCM channels (the 1-D plant, or with
``--arm`` the 6-DoF arm of a scan scenario)."""

from __future__ import annotations

import argparse
import time

from usdrake.commands import add_scenario_arguments, load_scenario_args
from usdrake.commands.args import (
    add_budget_argument,
    add_progress_argument,
    check_budget,
    number_in,
    output_file,
    show_progress,
)
from usdrake.errors import UsageError

HELP = (
    "Run a sim plant as an LCM robot driver (USDRAKE_* channels): the 1-D plant, or --arm the "
    "6-DoF arm of a scan; --with-controller also runs the controller in this process (memq://)."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_arguments(
        p,
        "scenario YAML: 1-D (plant: !Lcm {url: ...} for the bus), or with --arm a scan "
        "scenario (plant: !Lcm3d {url: tcpq://127.0.0.1:PORT})",
    )
    p.add_argument(
        "--arm",
        action="store_true",
        help="drive the 6-DoF arm of a scan scenario (arm, phantom, F/T sensor, joint limits)",
    )
    p.add_argument(
        "--duration",
        type=number_in(0.0, 3600.0, lo_open=True, why="seconds of ticks"),
        help="seconds to run (default: the scenario's duration)",
    )
    p.add_argument(
        "--with-controller",
        action="store_true",
        help="run controller + driver end to end in one process over memq:// and print metrics",
    )
    p.add_argument(
        "--fault", help="inject the faults of a case of `usdrake faults` (its name or kind; 1-D)"
    )
    p.add_argument("--spec", metavar="FAULTS.yaml", help="cases of --fault (default: built in)")
    p.add_argument(
        "--record", type=output_file, metavar="LOG", help="record all channels to an LCM log"
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="pace the driver to the wall clock (a robot) instead of ticking in lockstep, "
        "trying SCHED_FIFO, locked memory and a frozen GC (each not permitted is reported, "
        "and the loop runs without it)",
    )
    p.add_argument(
        "--hub",
        action="store_true",
        help="--arm on tcpq://127.0.0.1:PORT: also run the LCM hub there for the run",
    )
    p.add_argument(
        "--json", type=output_file, help="--arm: write the ground-truth metrics to this file"
    )
    add_progress_argument(p)
    add_budget_argument(p)


def run(args: argparse.Namespace) -> int:
    if args.arm:
        return _run_arm(args)
    if args.hub or args.json:
        raise UsageError("--hub and --json go with --arm (the 6-DoF driver)")
    from usdrake.hardware.faults import load_fault_spec, plan

    scenario = load_scenario_args(args)
    duration = scenario.duration if args.duration is None else args.duration
    check_budget(duration / scenario.time_step, "duration / time_step", args)
    faults, fault_name = plan(None), "none"
    if args.fault:
        cases = load_fault_spec(args.spec)
        matches = [c for c in cases if c.name == args.fault or args.fault in c.kinds]
        if not matches:
            names = ", ".join(repr(c.name) for c in cases)
            raise UsageError(f"--fault {args.fault!r} is not a case name or kind; one of: {names}")
        faults, fault_name = plan(matches[0]), matches[0].name
    if args.with_controller:
        from usdrake.commands.format import format_metrics
        from usdrake.hardware.cosim import run_cosim

        result = run_cosim(
            scenario, faults, duration=duration, record=args.record, realtime=args.realtime
        )
        m = result.metrics
        m.setdefault("final_k_e_hat", float(result.signals["k_e_hat"][-1]))
        m.setdefault("final_x_e_hat", float(result.signals["x_e_hat"][-1]))
        m.setdefault("final_x_e", float(result.truth["x_e"][-1]))
        print(
            f"controller (plant: lcm) + sim driver over memq://, {duration:g} s, "
            f"fault {fault_name}, wall {result.wall_time:.3f} s"
        )
        print(format_metrics(m))
        s = m["safety"]
        print(
            f"safety: first trip {','.join(s['first_trips']) or '-'}, latched "
            f"{','.join(s['trips']) or '-'}, trip time {s['trip_time']}, armed {s['armed']}, "
            f"rejected {s['n_rejected']}, clamped {s['n_clamped']}, "
            f"peak true force {s['peak_true_force']:.3f} N (limit {scenario.safety.force_limit:g})"
        )
        if result.realtime:
            print(result.realtime)
        if args.record:
            print(f"recorded {args.record} (+ .scenario.yaml)")
        return 0
    return _run_standalone(scenario, faults, duration, args)


def _run_standalone(scenario, faults, duration, args) -> int:
    """The driver alone on the scenario's LCM URL (``plant: !Lcm {url: ...}``, default
    memq://), paced to the wall clock, pumping its bus (``--realtime``: in real-time mode)."""
    import contextlib

    from pydrake.lcm import DrakeLcm

    from usdrake.hardware.driver import SimDriver, controller_scenario
    from usdrake.hardware.loop import ticks
    from usdrake.hardware.realtime import WARMUP, RealTime
    from usdrake.interrupt import checkpoint
    from usdrake.lcm.recording import recording

    url = controller_scenario(scenario).plant.url
    lcm = DrakeLcm(url)
    if url.startswith("memq://"):
        print("note: memq:// is in-process; a controller must run in this process to answer")
    with recording(lcm, args.record):
        driver = SimDriver(scenario, lcm, faults)
        period = scenario.time_step
        n = int(round(duration / period))
        rt = RealTime() if args.realtime else None
        with rt or contextlib.nullcontext():
            wall0 = time.perf_counter()
            for k, _ in ticks(n, period, "sleep", wall0, rt, int(round(WARMUP / period))):
                checkpoint()
                lcm.HandleSubscriptions(0)
                driver.step_to(k * period)
    _, truth = driver.log()
    print(
        f"driver on {url}: {n} ticks in {time.perf_counter() - wall0:.3f} s, "
        f"final x {truth['x'][-1]:.4f} m, final true force {truth['f_c_true'][-1]:.3f} N"
    )
    if rt is not None:
        print(rt.summary())
    return 0


def _run_arm(args: argparse.Namespace) -> int:
    """``--arm``: the scan scenario's arm as the driver (or with its controller in-process)."""
    import contextlib

    from usdrake.scan.scenario import Lcm3d, load_scan_scenario

    if args.fault:
        raise UsageError("--fault injects the faults of the 1-D driver; --arm has none yet")
    sc = load_scenario_args(args, load_scan_scenario)
    duration = sc.duration if args.duration is None else args.duration
    # the arm's MultibodyPlant steps at 1 ms or finer
    steps = duration / min(sc.time_step, 1e-3)
    check_budget(steps, "duration / plant time step", args)
    from usdrake.hardware.arm_cosim import run_arm_cosim, serve_arm_driver

    progress = show_progress(args)
    if args.with_controller and args.realtime:
        raise UsageError(
            "--realtime paces the arm driver of a two-process run; --with-controller runs "
            "both in one process in lockstep (drop one of them)"
        )
    if args.with_controller:
        result = run_arm_cosim(sc, duration=duration, record=args.record, progress=progress)
        _print_arm(result, "controller (plant: lcm) + arm driver over memq://")
        _print_controller(result.controller.metrics, sc.f_d)
        return _write_json(args, result)
    url = sc.plant.url if isinstance(sc.plant, Lcm3d) else "memq://"
    if url.startswith("memq://"):
        raise UsageError(
            "memq:// is in-process: use --with-controller, or set plant.url=tcpq://127.0.0.1:"
            "PORT (and --hub, or python -m usdrake.lcm.hub --port PORT)"
        )
    hub = contextlib.nullcontext(url)
    if args.hub:
        hub = _hub(url, duration)
    sync = "paced" if args.realtime else getattr(sc.plant, "sync", "lockstep")
    rt = None
    if args.realtime:
        from usdrake.hardware.realtime import RealTime

        rt = RealTime()
    with hub:
        print(f"arm driver on {url} ({sync}); waiting for the controller (usdrake scan)")
        result = serve_arm_driver(
            sc,
            url,
            duration,
            sync=sync,
            record=args.record,
            timeout=sc.plant.timeout,
            startup=sc.plant.startup,
            progress=progress,
            realtime=rt,
        )
    _print_arm(result, f"arm driver on {url} ({sync})")
    if rt is not None:
        print(rt.summary())
    return _write_json(args, result)


def _hub(url: str, duration: float):
    """A hub on the tcpq:// URL's port (127.0.0.1 only), for about the run's length."""
    from usdrake.lcm.hub import HOST, running_hub, tcpq_address

    if not url.startswith("tcpq://"):
        raise UsageError(f"--hub runs LCM's TCP hub: plant.url must be tcpq://{HOST}:PORT")
    host, port = tcpq_address(url)
    if host not in (HOST, "localhost"):
        raise UsageError(f"--hub binds {HOST} only; plant.url names {host!r}")
    return running_hub(port, max_time=3600.0 + 10.0 * duration, idle=600.0)


def _print_arm(result, what: str) -> None:
    m = result.metrics
    print(f"{what}: {m['ticks']} ticks, wall {result.wall_time:.2f} s")
    if "scan_band" in m:
        b = m["scan_band"]
        print(
            f"true force during the scan: MSE {m['scan_mse']:.4f} N^2, band {b['min']:.3f} - "
            f"{b['max']:.3f} N (mean {b['mean']:.3f}), peak {m['peak_force']:.3f} N"
        )
    print(
        f"final true force {m['final_true_force_n']:.3f} N, clearance "
        f"{1e3 * m['final_clearance_m']:.2f} mm; commands refused {m['rejected_commands']}, "
        f"joints within limits {m['joints_within_limits']}"
    )


def _print_controller(m: dict, f_d: float) -> None:
    from usdrake.commands.format import format_scan_metrics

    if "scan_band" in m:
        print("controller's view (measured force):")
        print(format_scan_metrics(m, f_d))


def _write_json(args: argparse.Namespace, result) -> int:
    if args.json:
        from usdrake.config import to_dict
        from usdrake.outputs import write_json

        data = {"metrics": result.metrics, "scenario": to_dict(result.scenario)}
        if result.controller is not None:
            data["controller_metrics"] = result.controller.metrics
        write_json(args.json, data)
        print(f"wrote {args.json}")
    return 0
