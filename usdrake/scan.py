"""A 3-D ultrasound scan: approach, contact, scan along a path, retract (paper section 5).

The same force controller as the 1-D study (``usdrake.controller``) drives the 3-D arm plant
(``usdrake.plants.arm3d``) through the F/T sensor model, the gravity compensator (eq. 1-6) and
two probe-axis adapters: force is controlled along the probe axis, position across it
(section 2.3). The probe axis follows the phantom's geometric surface normal along the path
(the perception issue replaces it by normals from a point cloud).
"""

# No ``from __future__ import annotations``: yaml_load_typed needs real field types.
import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Multiplexer
from tqdm.auto import tqdm

from usdrake.analysis.metrics import fluctuation_band, mse, peak_overshoot
from usdrake.controller import add_force_controller
from usdrake.identification.gravity import GravityParams
from usdrake.phantoms import PHANTOM_NAMES, make_phantom
from usdrake.plants.arm3d import (
    Arm3dConfig,
    add_arm3d_plant,
    controller_plant,
    probe_tool_gravity,
    solve_ik,
)
from usdrake.scenario import Scenario, ScenarioError, load_yaml_dataclass
from usdrake.systems import (
    FTSensor,
    FTSensorParams,
    GravityCompensator,
    ProbeAxisCommand,
    ProbeAxisPosition,
    ScanPath,
)

SCAN_LOG = ("f_c_true", "f_c", "x", "x_d", "x_r_hat", "k_e_hat", "x_e_hat", "tilt")
"""Logged columns: true and measured normal force [N], probe-axis positions [m], estimates,
probe-axis tilt from the path normal [rad]."""


def experiment_controller() -> Scenario:
    """The paper's experimental gains (section 5): f_d 6 N, m 4, b 480, k 200, k_e_hat 1000,
    alpha = beta = 1, k_i 0.2; x_e_hat(0) = 0 (the path lies on the surface, as the RGB-D
    camera gives it); the probe starts 20 mm above the skin."""
    return Scenario(
        controller="iaac",
        f_d=6.0,
        m=4.0,
        b=480.0,
        k=200.0,
        k_e_hat0=1000.0,
        k_i=0.2,
        x_e_hat0=0.0,
        x0=0.02,
        duration=1.0,
    )


@dataclass
class ScanScenario:
    """One scan. ``controller``: the force controller's fields of a 1-D Scenario (its plant
    fields - contact, surface, k_e, servo - are unused here). Phantom pose (identity rotation)
    ``phantom_xyz`` [m] in the robot base frame; path from ``path_start`` to ``path_end``
    [m, in the phantom frame (x, y)] at ``scan_speed`` [m/s], probe array turned by
    ``yaw_deg`` about the normal (90: the 50 mm array across a scan along x)."""

    controller: Scenario = field(default_factory=experiment_controller)
    phantom: str = "flat"
    phantom_xyz: list[float] = field(default_factory=lambda: [0.6, 0.17, 0.05])
    path_start: list[float] = field(default_factory=lambda: [-0.04, 0.0])
    path_end: list[float] = field(default_factory=lambda: [0.04, 0.0])
    path_spacing: float = 0.002
    scan_speed: float = 0.01
    yaw_deg: float = 90.0
    path_offset: float = 0.0
    """Height error [m] of the planned path along the normal at its start (positive: planned
    above the true skin), e.g. the RGB-D camera's depth error."""
    path_drift: float = 0.0
    """Extra height error [m] accumulated linearly to the end of the path (a tilted plan)."""
    dwell: float = 2.0
    """Time [s] at the first point: approach from x0 and contact, before the probe moves."""
    hold_end: float = 0.5
    retract_height: float = 0.05
    retract_time: float = 1.0
    plant_time_step: float = 0.001
    diffik_time_step: float = 0.002
    """Period [s] of the differential IK (the robot's Cartesian interface); 0.01 runs ~15 %
    faster at 1 ms (benchmarks/scan_speed.py notes) but is further from a 500 Hz robot."""
    ft_period: float = 0.001
    """F/T sensor sample period [s] (1 kHz)."""
    flat_as_box: bool = True
    """Model the ``flat`` phantom as a compliant Box primitive instead of its tet mesh: the
    same contact (10 s IAAC scan: MSE 0.3450 vs 0.3451 N^2, identical band) with fewer contact
    polygons, 1.46x faster at 1 ms. False uses the generated mesh."""
    ft_noise_std: list[float] = field(
        default_factory=lambda: [0.06, 0.06, 0.06, 0.005, 0.005, 0.005]
    )
    """F/T sensor white noise per sample [N, N m] (gamma-82 class); zeros for an ideal sensor."""
    ft_bias: list[float] = field(default_factory=lambda: [0.8, -0.5, 1.5, 0.02, -0.01, 0.01])
    """Sensor zero F_0, M_0 [N, N m], assumed identified (eq. 3-6) and removed by eq. 1."""
    seed: int = 0

    def validate(self) -> "ScanScenario":
        self.controller.validate()
        if self.phantom not in PHANTOM_NAMES:
            raise ScenarioError(
                f"phantom = {self.phantom!r} is not one of {', '.join(PHANTOM_NAMES)}"
            )
        for name in ("phantom_xyz", "path_start", "path_end", "ft_noise_std", "ft_bias"):
            n = {"phantom_xyz": 3, "ft_noise_std": 6, "ft_bias": 6}.get(name, 2)
            v = getattr(self, name)
            if len(v) != n or not all(math.isfinite(a) for a in v):
                raise ScenarioError(f"{name} = {v!r} must be {n} finite numbers")
        checks = (
            ("path_spacing", self.path_spacing, 1e-4, 0.05),
            ("scan_speed", self.scan_speed, 1e-4, 0.2),
            ("yaw_deg", self.yaw_deg, -360.0, 360.0),
            ("path_offset", self.path_offset, -0.02, 0.02),
            ("path_drift", self.path_drift, -0.02, 0.02),
            ("dwell", self.dwell, 0.0, 60.0),
            ("hold_end", self.hold_end, 0.0, 60.0),
            ("retract_height", self.retract_height, 0.0, 0.3),
            ("retract_time", self.retract_time, 0.01, 10.0),
            ("plant_time_step", self.plant_time_step, 1e-4, 0.002),
            ("diffik_time_step", self.diffik_time_step, 1e-4, 0.05),
            ("ft_period", self.ft_period, 1e-4, 0.02),
        )
        for name, value, lo, hi in checks:
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ScenarioError(f"{name} = {value!r} is outside [{lo:g}, {hi:g}]")
        if min(self.ft_noise_std) < 0:
            raise ScenarioError(f"ft_noise_std = {self.ft_noise_std!r} must be >= 0")
        ph = make_phantom(self.phantom)
        for name in ("path_start", "path_end"):
            x, y = getattr(self, name)
            if not ph.contains(x, y):
                raise ScenarioError(
                    f"{name} = {[x, y]!r} lies outside phantom {self.phantom!r}'s footprint "
                    f"{ph.extent!r} [m]"
                )
        return self

    @property
    def path_length(self) -> float:
        return float(np.hypot(*(np.subtract(self.path_end, self.path_start))))

    @property
    def scan_window(self) -> tuple[float, float]:
        """[start, end] [s] of the motion along the path."""
        return self.dwell, self.dwell + self.path_length / self.scan_speed

    @property
    def duration(self) -> float:
        return self.scan_window[1] + self.hold_end + self.retract_time

    def replace(self, **changes) -> "ScanScenario":
        return dataclasses.replace(self, **changes).validate()


def load_scan_scenario(path: str | Path | None = None) -> ScanScenario:
    """Load a ScanScenario from YAML (unknown fields are an error) and validate it."""
    return load_yaml_dataclass(ScanScenario, path, ScanScenario()).validate()


def path_waypoints(sc: ScanScenario) -> tuple[list[float], list[RigidTransform]]:
    """Times [s] and nominal skin frames X_WN along the scan (hold, move, hold, retract)."""
    ph = make_phantom(sc.phantom)
    X_WPh = RigidTransform(list(sc.phantom_xyz))
    n = max(2, int(math.ceil(sc.path_length / sc.path_spacing)) + 1)
    s = np.linspace(0.0, 1.0, n)
    pts = np.asarray(sc.path_start) + s[:, None] * (np.subtract(sc.path_end, sc.path_start))
    yaw = math.radians(sc.yaw_deg)
    frames = [
        X_WPh
        @ ph.surface_frame(float(x), float(y), yaw)
        @ RigidTransform([0.0, 0.0, sc.path_offset + si * sc.path_drift])
        for (x, y), si in zip(pts, s, strict=True)
    ]
    t0, t1 = sc.scan_window
    return timed_waypoints(sc, frames, t0 + s * (t1 - t0))


def timed_waypoints(
    sc: ScanScenario, frames: list[RigidTransform], scan_times
) -> tuple[list[float], list[RigidTransform]]:
    """The scan timeline around ``frames`` (reached at ``scan_times`` [s]): hold frames[0]
    from t = 0 (approach and contact, ``sc.dwell``), move through the frames, hold the last
    for ``sc.hold_end``, retract ``sc.retract_height`` along its +Nz in ``sc.retract_time``."""
    times = [0.0] + [float(t) for t in scan_times]
    poses = [frames[0]] + list(frames)
    t_hold = times[-1] + sc.hold_end
    up = RigidTransform([0.0, 0.0, sc.retract_height])
    times += [t_hold, t_hold + sc.retract_time]
    poses += [frames[-1], frames[-1] @ up]
    if sc.hold_end == 0.0:
        times.pop(-2)
        poses.pop(-2)
    if times[1] == 0.0:  # no dwell: the scan starts at t = 0
        times.pop(0)
        poses.pop(0)
    return times, poses


@dataclass
class ScanResult:
    scenario: ScanScenario
    t: np.ndarray
    signals: dict[str, np.ndarray]
    metrics: dict
    wall_time: float
    html: str | None = None

    def to_json(self, path: str | Path) -> None:
        data = {
            "metrics": self.metrics,
            "scenario": dataclasses.asdict(self.scenario),
            "wall_time_s": self.wall_time,
        }
        Path(path).write_text(json.dumps(data, indent=2))


Waypoints = tuple[list[float], list[RigidTransform]]
"""(times [s], nominal skin frames X_WN) of a scan, as :func:`path_waypoints` returns."""


def build_scan_diagram(sc: ScanScenario, meshcat=None, waypoints: Waypoints | None = None):
    """The closed loop: arm plant + F/T chain + probe-axis adapters + force controller.
    ``waypoints`` replaces the geometric path of :func:`path_waypoints` (e.g. a path planned
    on a point cloud); the scan window of ``sc`` still defines the metrics."""
    sc.validate()
    times, poses = path_waypoints(sc) if waypoints is None else waypoints
    X_start = poses[0] @ RigidTransform([0.0, 0.0, sc.controller.x0])
    q0 = solve_ik(controller_plant(RigidTransform()), X_start)
    builder = DiagramBuilder()
    X_WPh = RigidTransform(list(sc.phantom_xyz))
    plant = add_arm3d_plant(
        builder,
        sc.phantom,
        X_WPh,
        q0,
        Arm3dConfig(time_step=sc.plant_time_step, diffik_time_step=sc.diffik_time_step),
        flat_as_box=sc.flat_as_box,
    )
    path = builder.AddNamedSystem("scan_path", ScanPath(times, poses))

    weight, com = probe_tool_gravity()
    zero = GravityParams(F_0=tuple(sc.ft_bias[:3]), M_0=tuple(sc.ft_bias[3:]))
    sensor = builder.AddNamedSystem(
        "ft_sensor",
        FTSensor(
            FTSensorParams(
                gravity=zero,  # gravity is physical here: the weld load already carries it
                noise_std=tuple(sc.ft_noise_std),
                drift_rate=(0.0,) * 6,
                period=sc.ft_period,
                seed=sc.seed,
            )
        ),
    )
    builder.Connect(plant.F_S_S, sensor.GetInputPort("F_c_S"))
    builder.Connect(plant.R_WS, sensor.GetInputPort("R_BS"))
    tool = dataclasses.replace(zero, G_s=weight, p_SCm=com)
    compensator = builder.AddNamedSystem("gravity_compensator", GravityCompensator(tool))
    builder.Connect(sensor.get_output_port(), compensator.get_input_port(0))
    builder.Connect(plant.R_WS, compensator.get_input_port(1))

    axis = builder.AddNamedSystem("probe_axis_position", ProbeAxisPosition())
    builder.Connect(plant.X_WP, axis.GetInputPort("X_WP"))
    builder.Connect(path.get_output_port(), axis.GetInputPort("X_WN"))
    command = builder.AddNamedSystem("probe_axis_command", ProbeAxisCommand())
    builder.Connect(path.get_output_port(), command.GetInputPort("X_WN"))
    builder.Connect(command.get_output_port(), plant.X_WP_d)

    ctrl = add_force_controller(builder, sc.controller)
    for port in ctrl.f_c:
        builder.Connect(compensator.GetOutputPort("f_c"), port)
    builder.Connect(axis.GetOutputPort("x"), ctrl.x)
    builder.Connect(ctrl.x_d, command.GetInputPort("x_d"))

    mux = builder.AddNamedSystem("log_mux", Multiplexer([1, 1, 1, 1, 1, 2, 1]))
    sources = (
        plant.f_c_true,
        compensator.GetOutputPort("f_c"),
        axis.GetOutputPort("x"),
        ctrl.x_d,
        ctrl.x_r_hat,
        ctrl.estimates,
        axis.GetOutputPort("tilt"),
    )
    for i, port in enumerate(sources):
        builder.Connect(port, mux.get_input_port(i))
    logger = LogVectorOutput(mux.get_output_port(), builder, sc.controller.time_step)
    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, plant.scene_graph, meshcat, MeshcatVisualizerParams(publish_period=0.02)
        )
    diagram = builder.Build()
    return diagram, plant, logger, visualizer, q0


def scan_metrics(sc: ScanScenario, t: np.ndarray, f: np.ndarray) -> dict:
    """Overshoot at contact (max f_c - f_d before the scan starts), overshoot during the scan
    (max f_c - f_d while moving: curved phantoms), MSE and fluctuation band of the true force
    during the scan window."""
    t0, t1 = sc.scan_window
    f_d = sc.controller.f_d
    before = t < t0 if t0 > 0 else t <= t1
    over = peak_overshoot(f[before], f_d)
    during = (t >= t0) & (t <= t1)
    scan_over = peak_overshoot(f[during], f_d)
    return {
        "contact_overshoot": over,
        "contact_overshoot_pct": 100.0 * over / f_d,
        "scan_overshoot": scan_over,
        "scan_overshoot_pct": 100.0 * scan_over / f_d,
        "scan_mse": mse(t, f, f_d, t_start=t0, t_end=t1),
        "scan_band": fluctuation_band(t, f, t0, t1),
        "scan_window": [t0, t1],
        "peak_force": float(np.max(f)),
    }


def run_scan(
    sc: ScanScenario,
    progress: bool = False,
    meshcat=None,
    duration: float | None = None,
    waypoints: Waypoints | None = None,
) -> ScanResult:
    """Simulate the scan (optionally recording to ``meshcat``); metrics on the true force.
    ``waypoints``: see :func:`build_scan_diagram`."""
    diagram, plant, logger, visualizer, q0 = build_scan_diagram(sc, meshcat, waypoints)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.diffik.SetPositions(plant.diffik.GetMyMutableContextFromRoot(context), q0)
    if visualizer is not None:
        visualizer.StartRecording()
    end = sc.duration if duration is None else duration
    start = time.perf_counter()
    simulator.Initialize()
    steps = max(1, int(round(end / 0.1)))
    for i in tqdm(
        range(1, steps + 1), disable=not progress, desc=f"scan {sc.phantom}", unit="0.1s"
    ):
        simulator.AdvanceTo(end * i / steps)
    wall = time.perf_counter() - start
    html = None
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        html = meshcat.StaticHtml()
    log = logger.FindLog(context)
    t, data = log.sample_times(), log.data()
    signals = {name: data[i].copy() for i, name in enumerate(SCAN_LOG)}
    metrics = scan_metrics(sc, t, signals["f_c_true"]) if end >= sc.scan_window[1] else {}
    metrics["real_time_factor"] = end / wall
    return ScanResult(sc, t, signals, metrics, wall, html)


def plot_scan(result: ScanResult, path: str | Path | None = None):
    """Force (true and measured), probe-axis position and estimates of a scan."""
    import matplotlib.pyplot as plt

    s, t, sc = result.signals, result.t, result.scenario
    t0, t1 = sc.scan_window
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(t, s["f_c"], lw=0.6, alpha=0.6, label="f_c measured (F/T, compensated)")
    ax[0].plot(t, s["f_c_true"], lw=1.2, label="f_c true (contact)")
    ax[0].axhline(sc.controller.f_d, color="k", ls="--", lw=0.8, label="f_d")
    ax[0].set_ylabel("force [N]")
    ax[0].legend(fontsize=8)
    for name in ("x", "x_d", "x_r_hat", "x_e_hat"):
        ax[1].plot(t, 1e3 * s[name], label=name)
    ax[1].set_ylabel("along the normal [mm]")
    ax[1].legend(fontsize=8, ncol=4)
    ax[2].plot(t, s["k_e_hat"], label="k_e_hat")
    ax[2].set_ylabel("k_e_hat [N/m]")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.axvspan(t0, t1, color="0.92", zorder=-1)
    fig.suptitle(
        f"{sc.controller.controller.upper()} scan on the {sc.phantom} phantom (grey: scanning)"
    )
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return Path(path)
    return fig
