"""ProbeAxisAdapter: the 3-D arm seen as the 1-D plant of eq. 7, both ways, in one system."""

from __future__ import annotations

import math
import sys

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from usdrake.scan.sequencer import is_force_mode


def axis_parts(X, scalar_is_float: bool) -> tuple:
    """(p_W, n_W) of a pose X: its translation and its +z axis, as Python floats for double
    poses (cheaper to compute with than numpy scalars, the same IEEE results)."""
    p, n = X.translation(), X.rotation().col(2)
    if scalar_is_float:
        return p.tolist(), n.tolist()
    return p, n


def axis_height(p_WP, p_WN, n) -> object:
    """x = Nz . (p_WP - p_WN) [m]: the probe face's height above the nominal skin point."""
    d = [p_WP[0] - p_WN[0], p_WP[1] - p_WN[1], p_WP[2] - p_WN[2]]
    return n[0] * d[0] + n[1] * d[1] + n[2] * d[2]


def axis_tilt(a, n) -> object:
    """Angle [rad] between the probe axis ``a`` and the normal ``n`` (unit vectors)."""
    c = a[0] * n[0] + a[1] * n[1] + a[2] * n[2]
    if isinstance(c, float):  # the same libm acos and clamp, without pydrake's dispatch
        return math.acos(min(1.0, max(-1.0, c)))
    import pydrake.math as dm

    return dm.acos(dm.min(1.0 + 0.0 * c, dm.max(-1.0 + 0.0 * c, c)))


def command_pose(pose_type: type, X_WN, x_d):
    """X_WP_d = X_WN Tz(x_d): the face frame x_d [m] along the outward normal +Nz, as a
    ``pose_type`` (the RigidTransform_ of the scalar type)."""
    R = X_WN.rotation()
    return pose_type(R, X_WN.translation() + R.col(2) * x_d)


def selected_height(context, x_d_port, mode_port, x_cmd_port):
    """x_d in the sequencer's force modes (or with ``mode`` unconnected), else x_cmd."""
    x_d = x_d_port.EvalBasicVector(context).GetAtIndex(0)
    if mode_port.HasValue(context):
        mode = mode_port.EvalBasicVector(context).GetAtIndex(0)
        if not is_force_mode(mode if isinstance(mode, float) else mode.value()):
            return x_cmd_port.EvalBasicVector(context).GetAtIndex(0)
    return x_d


@TemplateSystem.define("ProbeAxisAdapter_", scope=sys.modules[__name__])
def ProbeAxisAdapter_(T):
    class Impl(LeafSystem_[T]):
        """The 3-D arm as the 1-D plant of the force controller, both ways, along the nominal
        skin frame N of the scan path: the measured pose as the 1-D x, the 1-D command as a
        pose. This is how the 1-D controller (x positive away from the body, paper section
        2.3: force along the probe axis, position control across it) drives the arm.

        Inputs ``X_WP`` (measured probe face pose), ``X_WN`` (nominal skin frame, Nz out of the
        body), both abstract RigidTransform; ``x_d`` [m] (the force controller's), and from a
        :class:`~usdrake.scan.sequencer.ScanSequencer` ``mode`` and ``x_cmd`` [m] (in its
        position modes the probe goes to ``x_cmd``; ``mode`` unconnected: always ``x_d``).
        Outputs ``x`` = Nz . (p_WP - p_WN) [m] (x < 0 presses into the skin), ``tilt`` [rad]
        (angle between +Pz and +Nz) and ``X_WP_d`` = X_WN Tz(x_d or x_cmd).
        """

        def _construct(self, converter=None) -> None:
            LeafSystem_[T].__init__(self, converter)
            self._pose_type = RigidTransform_[T]  # looked up once, not per command
            model = AbstractValue.Make(RigidTransform_[T]())
            self.measured_port = self.DeclareAbstractInputPort("X_WP", model)
            self.nominal_port = self.DeclareAbstractInputPort("X_WN", model)
            self.x_d_port = self.DeclareVectorInputPort("x_d", 1)
            self.mode_port = self.DeclareVectorInputPort("mode", 1)
            self.x_cmd_port = self.DeclareVectorInputPort("x_cmd", 1)
            poses = {
                self.input_port_ticket(self.measured_port.get_index()),
                self.input_port_ticket(self.nominal_port.get_index()),
            }
            command = {self.input_port_ticket(self.nominal_port.get_index())} | {
                self.input_port_ticket(p.get_index())
                for p in (self.x_d_port, self.mode_port, self.x_cmd_port)
            }
            self.DeclareVectorOutputPort("x", 1, self._calc_x, prerequisites_of_calc=poses)
            self.DeclareVectorOutputPort("tilt", 1, self._calc_tilt, prerequisites_of_calc=poses)
            self.DeclareAbstractOutputPort(
                "X_WP_d",
                lambda: AbstractValue.Make(RigidTransform_[T]()),
                self._calc_command,
                prerequisites_of_calc=command,
            )

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, converter=converter)

        def _calc_x(self, context, output) -> None:
            p_WP = self.measured_port.Eval(context).translation()
            p_WN, n = axis_parts(self.nominal_port.Eval(context), T is float)
            output.SetAtIndex(0, axis_height(p_WP.tolist() if T is float else p_WP, p_WN, n))

        def _calc_tilt(self, context, output) -> None:
            a = self.measured_port.Eval(context).rotation().col(2)
            n = self.nominal_port.Eval(context).rotation().col(2)
            if T is float:
                a, n = a.tolist(), n.tolist()
            output.SetAtIndex(0, axis_tilt(a, n))

        def _calc_command(self, context, output) -> None:
            x = selected_height(context, self.x_d_port, self.mode_port, self.x_cmd_port)
            output.set_value(command_pose(self._pose_type, self.nominal_port.Eval(context), x))

    return Impl


ProbeAxisAdapter = ProbeAxisAdapter_[None]
