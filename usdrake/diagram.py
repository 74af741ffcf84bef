"""build_diagram(scenario): plant + force controller + one logger, as a Drake Diagram."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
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


SensorChain = Callable[[DiagramBuilder, Scenario, OutputPort], OutputPort]
"""Adds systems between the plant's true contact force and the controller (e.g. F/T sensor +
gravity compensator); takes the true ``f_c`` port and returns the port the controller reads."""


def build_diagram(
    scenario: Scenario,
    log_period: float | None = None,
    sensor_chain: SensorChain | None = None,
) -> Handles:
    """The closed loop of the paper's Fig. 10 for ``scenario`` (validated first). The logger's
    ``f_c`` column is the plant's true contact force (``f_c_true``), whatever the controller
    measures."""
    scenario.validate()
    builder = DiagramBuilder()
    if scenario.contact == "hydroelastic":
        from usdrake.plants.hydro1d import add_hydro1d_plant

        plant = add_hydro1d_plant(builder, scenario)
    else:
        plant = add_sim1d_plant(builder, scenario)
    ctrl = add_force_controller(builder, scenario)
    if sensor_chain is None and scenario.ft_sensor:
        from usdrake.plants.ft_chain import FTChainConfig, make_ft_chain

        sensor_chain = make_ft_chain(
            FTChainConfig(
                compensation=scenario.ft_compensation, probe_tilt_deg=scenario.probe_tilt_deg
            )
        )
    measured = plant.f_c if sensor_chain is None else sensor_chain(builder, scenario, plant.f_c)
    for port in ctrl.f_c:
        builder.Connect(measured, port)
    builder.Connect(plant.x, ctrl.x)
    builder.Connect(ctrl.x_d, plant.x_d)
    mux = builder.AddNamedSystem("log_mux", Multiplexer([1, 1, 1, 1, 1, 2]))
    f_c_log = plant.f_c_true if plant.f_c_true is not None else plant.f_c
    for i, port in enumerate((f_c_log, plant.x, ctrl.x_d, ctrl.x_r_hat, plant.x_e, ctrl.estimates)):
        builder.Connect(port, mux.get_input_port(i))
    logger = LogVectorOutput(mux.get_output_port(), builder, log_period or scenario.time_step)
    logger.set_name("logger")
    diagram = builder.Build()
    diagram.set_name(f"usdrake_1d_{scenario.controller}")
    return Handles(diagram, logger, plant, ctrl)
