"""One Drake LeafSystem per concept; each is a TemplateSystem (float and AutoDiffXd)."""

from usdrake.systems.adaptive_estimator import AdaptiveEstimator, AdaptiveEstimator_
from usdrake.systems.contact_force import ProbeContactForce, ProbeContactForce_
from usdrake.systems.frame_pose import FramePose, FramePose_
from usdrake.systems.ft_sensor import FTSensor, FTSensor_, FTSensorParams
from usdrake.systems.gravity_compensator import GravityCompensator, GravityCompensator_
from usdrake.systems.integral_admittance import IntegralAdmittance, IntegralAdmittance_
from usdrake.systems.position_servo import PositionServo1D, PositionServo1D_
from usdrake.systems.probe_axis_command import ProbeAxisCommand, ProbeAxisCommand_
from usdrake.systems.probe_axis_position import ProbeAxisPosition, ProbeAxisPosition_
from usdrake.systems.rls_estimator import RlsEstimator, RlsEstimator_
from usdrake.systems.scan_path import ScanPath, ScanPath_
from usdrake.systems.skin_contact import SkinContact1D, SkinContact1D_, SurfaceProfile
from usdrake.systems.surface_motion import SurfaceMotion, SurfaceMotion_
from usdrake.systems.weld_force import WeldForceReading, WeldForceReading_
from usdrake.systems.weld_wrench import WeldWrench, WeldWrench_

__all__ = [
    "AdaptiveEstimator",
    "AdaptiveEstimator_",
    "FTSensor",
    "FTSensorParams",
    "FTSensor_",
    "GravityCompensator",
    "GravityCompensator_",
    "IntegralAdmittance",
    "ProbeContactForce",
    "ProbeContactForce_",
    "IntegralAdmittance_",
    "PositionServo1D",
    "PositionServo1D_",
    "RlsEstimator",
    "RlsEstimator_",
    "SkinContact1D",
    "SkinContact1D_",
    "SurfaceMotion",
    "SurfaceMotion_",
    "SurfaceProfile",
    "WeldForceReading",
    "WeldForceReading_",
    "FramePose",
    "FramePose_",
    "ProbeAxisCommand",
    "ProbeAxisCommand_",
    "ProbeAxisPosition",
    "ProbeAxisPosition_",
    "ScanPath",
    "ScanPath_",
    "WeldWrench",
    "WeldWrench_",
]

from usdrake.systems.safety_supervisor import (  # noqa: E402
    SafetyLimits,
    SafetySupervisor,
    SafetySupervisor_,
)

__all__ += ["SafetyLimits", "SafetySupervisor", "SafetySupervisor_"]
