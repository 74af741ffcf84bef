"""Effective contact stiffness k_e of a phantom for a rigid flat probe face, measured in Drake.

A small discrete MultibodyPlant (hydroelastic contact, ``lagged`` approximation by default):
the phantom welded so that its surface frame S at (x, y) is the world frame (normal = +Wz), and
a rigid hydroelastic box probe (face 10 x 50 mm, 0.5 kg, no gravity) on a prismatic joint along
Wz, held by the plant's implicit PD actuator at a sequence of depths. At each depth the probe
settles quasi-statically; we record its actual face depth d = -q (below the analytic surface
point) and the contact force F on the probe (generalized contact force of the joint, +Wz; also
summed from ContactResults as a cross-check), then fit F = k_e d + F_0 by least squares.

For a flat compliant box of thickness h far wider than the probe, Drake's pressure field is
p = E * depth / (h / 2) (distance to the boundary over the maximum distance), so the force on a
fully immersed flat face of area A is exactly F = E A d / (h / 2): see
:func:`predicted_box_stiffness`.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from usdrake.phantoms.sdf import add_phantom, write_phantom
from usdrake.phantoms.shapes import Phantom

PROBE_FACE = (0.010, 0.050)
"""Probe face size [m] along the surface frame's Sx (scan direction) and Sy."""

PROBE_HEIGHT = 0.02
PROBE_MASS = 0.5
DEFAULT_DEPTHS = (0.001, 0.002, 0.003, 0.004, 0.005, 0.006)


def predicted_box_stiffness(modulus: float, area: float, thickness: float) -> float:
    """k_e = E A / (h / 2) [N/m] of a flat face of area A [m^2] pressed into a wide compliant
    box of thickness h [m] with hydroelastic modulus E [Pa] (depth < h / 2)."""
    return modulus * area / (0.5 * thickness)


@dataclass(frozen=True)
class StiffnessResult:
    """Quasi-static force-depth samples and their linear fit F = k_e d + offset."""

    phantom: str
    depths: np.ndarray
    """Actual probe-face depths below the analytic surface point [m]."""
    forces: np.ndarray
    """Contact force pushing the probe out of the body at each depth [N]."""
    k_e: float
    """Slope of the least-squares line [N/m]."""
    offset: float
    """Intercept of the line [N] (~0 when the mesh top matches the analytic surface)."""
    r2: float
    """Coefficient of determination of the fit (1 = perfectly linear)."""
    local_k: np.ndarray
    """Slopes between successive samples [N/m] (constant for a linear phantom)."""
    polygons: int
    """Contact polygons at the deepest sample (simulation cost grows with it)."""
    forces_contact_results: np.ndarray
    """The same force summed from the plant's ContactResults (a cross-check) [N]."""
    residual_speed: float
    """Largest probe speed at a sample [m/s] (how quasi-static the samples are)."""

    @property
    def max_relative_residual(self) -> float:
        """Largest |F - fit| / max(F): the nonlinearity over the sampled range."""
        fit = self.k_e * self.depths + self.offset
        return float(np.max(np.abs(self.forces - fit)) / np.max(np.abs(self.forces)))

    def local_k_at(self, force: float) -> float:
        """Tangent stiffness dF/dd [N/m] at contact force ``force`` [N] (interpolated between
        the sample intervals; e.g. at the scan's desired force f_d = 6 N)."""
        mid_forces = 0.5 * (self.forces[1:] + self.forces[:-1])
        return float(np.interp(force, mid_forces, self.local_k))

    def row(self) -> str:
        """One line of the k_e table."""
        lk = self.local_k
        return (
            f"{self.phantom:8s} k_e {self.k_e:7.0f} N/m  offset {self.offset:+6.2f} N  "
            f"R2 {self.r2:.4f}  nonlin {100 * self.max_relative_residual:4.1f} %  "
            f"dF/dd {lk.min():5.0f}..{lk.max():5.0f}  F({1e3 * self.depths[-1]:.1f} mm) "
            f"{self.forces[-1]:5.2f} N  dF/dd(6 N) {self.local_k_at(6.0):5.0f}  "
            f"polygons {self.polygons}"
        )


def measure_stiffness(
    phantom: Phantom,
    xy: tuple[float, float] = (0.0, 0.0),
    yaw: float = 0.0,
    depths: Sequence[float] = DEFAULT_DEPTHS,
    *,
    time_step: float = 1e-3,
    approximation: str = "lagged",
    settle_time: float = 0.12,
    models_dir: str | Path | None = None,
) -> StiffnessResult:
    """Press the flat probe face into ``phantom`` along its normal at ``xy`` and fit k_e.

    ``yaw`` [rad] turns the probe about the normal (0: 10 mm edge along the phantom's x, 50 mm
    edge along y). ``depths`` [m] are the commanded depths, visited in order, each held for
    ``settle_time`` [s]. ``models_dir``: where ``NAME.sdf``/``.vtk`` of this exact phantom are;
    ``None`` writes them to a temporary directory first (so any Phantom object works).
    """
    if models_dir is None:
        with tempfile.TemporaryDirectory(prefix="usdrake_phantom_") as tmp:
            write_phantom(phantom, tmp)
            return measure_stiffness(
                phantom,
                xy,
                yaw,
                depths,
                time_step=time_step,
                approximation=approximation,
                settle_time=settle_time,
                models_dir=tmp,
            )

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=time_step,
        discrete_contact_approximation=approximation,
        contact_model="hydroelastic",
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    X_PhS = phantom.surface_frame(xy[0], xy[1], yaw)
    add_phantom(plant, phantom.name, X_PhS.inverse(), models_dir=models_dir)

    probe_instance = plant.AddModelInstance("probe")
    sx, sy = PROBE_FACE
    probe = plant.AddRigidBody(
        "probe",
        probe_instance,
        SpatialInertia.SolidBoxWithMass(PROBE_MASS, sx, sy, PROBE_HEIGHT),
    )
    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)
    AddContactMaterial(
        friction=CoulombFriction(phantom.mu_static, phantom.mu_dynamic), properties=props
    )
    X_BG = RigidTransform([0.0, 0.0, 0.5 * PROBE_HEIGHT])  # body origin = face centre
    plant.RegisterCollisionGeometry(probe, X_BG, Box(sx, sy, PROBE_HEIGHT), "face", props)
    joint = plant.AddJoint(
        PrismaticJoint("probe_z", plant.world_frame(), probe.body_frame(), [0.0, 0.0, 1.0])
    )
    actuator = plant.AddJointActuator("probe_z", joint)
    kp = 1e5
    actuator.set_controller_gains(PdControllerGains(p=kp, d=2.0 * np.sqrt(kp * PROBE_MASS)))
    plant.Finalize()
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.get_actuation_input_port().FixValue(plant_context, np.zeros(1))
    desired = plant.get_desired_state_input_port(probe_instance)
    joint.set_translation(plant_context, 0.002)
    desired.FixValue(plant_context, np.array([0.002, 0.0]))
    simulator.AdvanceTo(0.02)

    forces_port = plant.get_generalized_contact_forces_output_port(probe_instance)
    inspector = scene_graph.model_inspector()
    d_out, f_out, f_cr, speeds = [], [], [], []
    polygons = 0
    for depth in depths:
        desired.FixValue(plant_context, np.array([-float(depth), 0.0]))
        simulator.AdvanceTo(context.get_time() + settle_time)
        d_out.append(-joint.get_translation(plant_context))
        f_out.append(float(forces_port.Eval(plant_context)[0]))
        speeds.append(abs(joint.get_translation_rate(plant_context)))
        results = plant.get_contact_results_output_port().Eval(plant_context)
        infos = [
            results.hydroelastic_contact_info(i) for i in range(results.num_hydroelastic_contacts())
        ]
        polygons = sum(info.contact_surface().num_faces() for info in infos)
        f_z = 0.0
        for info in infos:  # F_Ac_W acts on the body of geometry M
            body_M = plant.GetBodyFromFrameId(inspector.GetFrameId(info.contact_surface().id_M()))
            sign = 1.0 if body_M.index() == probe.index() else -1.0
            f_z += sign * info.F_Ac_W().translational()[2]
        f_cr.append(f_z)

    d, f = np.array(d_out), np.array(f_out)
    A = np.column_stack([d, np.ones_like(d)])
    (k, c), *_ = np.linalg.lstsq(A, f, rcond=None)
    ss_res = float(np.sum((f - (k * d + c)) ** 2))
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    return StiffnessResult(
        phantom=phantom.name,
        depths=d,
        forces=f,
        k_e=float(k),
        offset=float(c),
        r2=1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
        local_k=np.diff(f) / np.diff(d),
        polygons=int(polygons),
        forces_contact_results=np.array(f_cr),
        residual_speed=float(max(speeds)),
    )
