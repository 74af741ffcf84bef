"""ProbeContactForce: the true normal contact force on the probe, from ContactResults."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("ProbeContactForce_")
def ProbeContactForce_(T):
    class Impl(LeafSystem_[T]):
        """Ground truth for logging and metrics: what the skin feels, free of the sensor's
        inertial load.

        Input ``contact_results``: MultibodyPlant ContactResults. Output ``f_c`` [N]: sum over
        the hydroelastic contacts that involve ``probe_geometry`` of the world-z component of
        the force on the probe (positive = skin pushes the probe up, i.e. the probe presses).
        Point contacts (the hydroelastic fallback) are added the same way.
        """

        def _construct(self, probe_geometry, converter=None) -> None:
            LeafSystem_[T].__init__(self, converter)
            self.probe_geometry = probe_geometry
            self.DeclareAbstractInputPort(
                "contact_results", AbstractValue.Make(ContactResults_[T]())
            )
            self.DeclareVectorOutputPort("f_c", 1, self._calc)

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, other.probe_geometry, converter=converter)

        def _calc(self, context, output) -> None:
            results = self.get_input_port(0).Eval(context)
            total = 0.0
            for i in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(i)
                surface = info.contact_surface()
                f_z = info.F_Ac_W().translational()[2]  # on the body of geometry M
                if surface.id_M() == self.probe_geometry:
                    total = total + f_z
                elif surface.id_N() == self.probe_geometry:
                    total = total - f_z
            for i in range(results.num_point_pair_contacts()):
                info = results.point_pair_contact_info(i)
                f_z = info.contact_force()[2]  # on body B
                pair = info.point_pair()
                if pair.id_B == self.probe_geometry:
                    total = total + f_z
                elif pair.id_A == self.probe_geometry:
                    total = total - f_z
            output.SetAtIndex(0, total)

    return Impl


ProbeContactForce = ProbeContactForce_[None]
