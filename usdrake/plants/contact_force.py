"""ProbeContactForce: the true normal contact force on the probe, from ContactResults."""

from __future__ import annotations

import sys

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform_
from pydrake.multibody.plant import ContactResults_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("ProbeContactForce_", scope=sys.modules[__name__])
def ProbeContactForce_(T):
    class Impl(LeafSystem_[T]):
        """Ground truth for logging and metrics: what the skin feels, free of the sensor's
        inertial load.

        Input ``contact_results``: MultibodyPlant ContactResults. Output ``f_c`` [N]: the sum of
        the forces on the probe from the contacts that involve ``probe_geometry``, projected on
        world +z (1-D plant) or, with ``project_on_pose``, on +Pz of the input ``X_WP`` (the
        probe face frame, +Pz = outward skin normal): positive when the probe presses.
        Hydroelastic contacts and point contacts (the hydroelastic fallback) both count.
        """

        def _construct(self, probe_geometry, project_on_pose: bool = False, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.probe_geometry = probe_geometry
            self.project_on_pose = bool(project_on_pose)
            self._results = self.DeclareAbstractInputPort(
                "contact_results", AbstractValue.Make(ContactResults_[T]())
            )
            if self.project_on_pose:
                self._pose = self.DeclareAbstractInputPort(
                    "X_WP", AbstractValue.Make(RigidTransform_[T]())
                )
            self.DeclareVectorOutputPort("f_c", 1, self._calc)

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, other.probe_geometry, other.project_on_pose, converter=converter)

        def _calc(self, context, output) -> None:
            results = self._results.Eval(context)
            is_float = T is float  # Python floats: the same IEEE results as numpy scalars
            if self.project_on_pose:
                axis = self._pose.Eval(context).rotation().col(2)
                axis = axis.tolist() if is_float else axis
            else:
                axis = (0.0, 0.0, 1.0)
            total = 0.0
            for i in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(i)
                surface = info.contact_surface()
                f = info.F_Ac_W().translational()  # on the body of geometry M
                f = f.tolist() if is_float else f
                f_n = f[0] * axis[0] + f[1] * axis[1] + f[2] * axis[2]
                if surface.id_M() == self.probe_geometry:
                    total = total + f_n
                elif surface.id_N() == self.probe_geometry:
                    total = total - f_n
            for i in range(results.num_point_pair_contacts()):
                info = results.point_pair_contact_info(i)
                f = info.contact_force()  # on body B
                f = f.tolist() if is_float else f
                f_n = f[0] * axis[0] + f[1] * axis[1] + f[2] * axis[2]
                pair = info.point_pair()
                if pair.id_B == self.probe_geometry:
                    total = total + f_n
                elif pair.id_A == self.probe_geometry:
                    total = total - f_n
            output.SetAtIndex(0, total)

    return Impl


ProbeContactForce = ProbeContactForce_[None]
