"""The canonical sampled-data loop of a digital controller board, in process (no ROS).

Sample at ``t_k``, compute during the period, apply from ``t_{k+1}``: the command computed from the samples of step
k drives the bridge over ``[t_{k+1}, t_{k+2})``, exactly as the lockstep plant node does over DDS.
"""

from __future__ import annotations

from collections.abc import Callable

from gfvsi_interfaces.schema import Measurement

from .simulator import InverterPlant


def simulate(
    plant: InverterPlant, controller: Callable[[Measurement], float], n_steps: int, v_initial: float = 0.0
) -> tuple[list[Measurement], list[float]]:
    """Run ``n_steps`` control periods.

    Parameters
    ----------
    plant : InverterPlant
    controller : callable
        Maps the measurement of step k to the voltage command (V) computed from it.
    n_steps : int
    v_initial : float
        The command in force over the first period, before any sample was processed (V).

    Returns
    -------
    measurements : list of Measurement
        One per step, ``n_steps`` long.
    commands : list of float
        ``commands[k]`` was computed from ``measurements[k]`` and applied over step k + 1.
    """
    measurements: list[Measurement] = []
    commands: list[float] = []
    held = v_initial
    for _ in range(n_steps):
        sample = plant.measure()
        measurements.append(sample)
        command = controller(sample)
        commands.append(command)
        plant.advance(held)
        held = command
    return measurements, commands
