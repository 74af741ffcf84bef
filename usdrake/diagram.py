"""build_diagram(scenario): plant + force controller + one logger, as a Drake Diagram."""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Multiplexer, VectorLogSink

from usdrake.controller import ControllerPorts, add_force_controller
from usdrake.plants.sim1d import PlantPorts, add_sim1d_plant
from usdrake.scenario import Scenario

LOG_SIGNALS = ("f_c", "x", "x_d", "x_r_hat", "x_e", "k_e_hat", "x_e_hat")
"""Columns of the logger, in order (units: N, m, m, m, m, N/m, m)."""


@dataclass
class Handles:
    diagram: Diagram
    logger: VectorLogSink
    plant: PlantPorts
    controller: ControllerPorts


def build_diagram(scenario: Scenario, log_period: float | None = None) -> Handles:
    """The closed loop of the paper's Fig. 10 for ``scenario`` (validated first)."""
    scenario.validate()
    builder = DiagramBuilder()
    plant = add_sim1d_plant(builder, scenario)
    ctrl = add_force_controller(builder, scenario)
    for port in ctrl.f_c:
        builder.Connect(plant.f_c, port)
    builder.Connect(plant.x, ctrl.x)
    builder.Connect(ctrl.x_d, plant.x_d)
    mux = builder.AddNamedSystem("log_mux", Multiplexer([1, 1, 1, 1, 1, 2]))
    for i, port in enumerate(
        (plant.f_c, plant.x, ctrl.x_d, ctrl.x_r_hat, plant.x_e, ctrl.estimates)
    ):
        builder.Connect(port, mux.get_input_port(i))
    logger = LogVectorOutput(mux.get_output_port(), builder, log_period or scenario.time_step)
    logger.set_name("logger")
    diagram = builder.Build()
    diagram.set_name(f"usdrake_1d_{scenario.controller}")
    return Handles(diagram, logger, plant, ctrl)
