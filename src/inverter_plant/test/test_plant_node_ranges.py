"""The plant node's static parameter ranges: taken from the grid model's constants, enforced by rclpy on a set and
at start-up, with the node's own checks still behind them for what a closed range cannot say."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from gfvsi_bringup.processes import claim_domain_id
from inverter_plant.grid import FREQUENCY_RANGE_HZ, HARMONIC_AMPLITUDE_RANGE, SCALE_RANGE
from inverter_plant.plant_node import PlantNode


@pytest.fixture
def context() -> Iterator[Context]:
    """An rclpy context on a domain of its own (the node is real and joins DDS)."""
    with claim_domain_id() as lease:
        context = Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        try:
            yield context
        finally:
            rclpy.try_shutdown(context=context)


def _reason(node: PlantNode, name: str, value: object) -> str:
    """Why ``node`` refuses ``name = value`` ("" if it takes it)."""
    [result] = node.set_parameters([Parameter(name, value=value)])
    return "" if result.successful else result.reason


def test_grid_ranges_are_the_models_and_rclpy_enforces_them(context: Context) -> None:
    node = PlantNode(context=context)
    try:
        for name, (low, high) in (("grid_frequency", FREQUENCY_RANGE_HZ), ("grid_voltage_scale", SCALE_RANGE),
                                  ("harmonic_5_amplitude", HARMONIC_AMPLITUDE_RANGE)):
            [declared] = node.describe_parameter(name).floating_point_range
            assert (declared.from_value, declared.to_value, declared.step) == (low, high, 0.0)
            assert _reason(node, name, high) == "" and _reason(node, name, low) == ""  # closed range
            assert f"{name} out of range" in _reason(node, name, high * 1.5 + 1.0)
        assert node.plant.grid.frequency == FREQUENCY_RANGE_HZ[0]  # the last value taken reached the model
        assert "out of range" in _reason(node, "l_th", -1e-4)
        assert "out of range" in _reason(node, "run_until_step", -2)
        assert "out of range" in _reason(node, "clock_period_steps", 0)
        assert "out of range" in _reason(node, "trip_current", float("inf"))  # the upper bound is the largest float
        # A closed range admits 0; the node's own check refuses a watchdog that never waits.
        assert "'watchdog_timeout' must be a positive number of seconds" in _reason(node, "watchdog_timeout", 0.0)
        # NaN is outside every range; the phase has none, and the model refuses it.
        assert "out of range" in _reason(node, "grid_frequency", float("nan"))
        assert "must not be NaN" in _reason(node, "harmonic_3_phase", float("nan"))
    finally:
        node.destroy_node()


def test_a_start_up_value_out_of_range_is_refused(context: Context) -> None:
    with pytest.raises(InvalidParameterValueException, match="grid_frequency out of range"):
        PlantNode(context=context, parameter_overrides=[Parameter("grid_frequency", value=2000.0)])
