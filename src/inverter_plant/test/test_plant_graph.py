"""Two real node processes over DDS: the plant and the proportional test controller in lockstep."""

from __future__ import annotations

import math
import os
import signal
from pathlib import Path

import pytest

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.processes import Graph
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph

N_STEPS = 2000
WATCHDOG_S = 1.5


def test_lockstep_publishes_every_step_once_in_order_and_trips_on_a_dead_controller(tmp_path: Path) -> None:
    params = load_parameters()
    # UDP only: the test SIGKILLs a process, which would leave Fast DDS shared-memory files behind.
    with Graph(tmp_path, udp_only=True) as graph:
        plant = graph.start(
            "plant", "inverter_plant.plant_node",
            {"run_until_step": 0, "watchdog_timeout": WATCHDOG_S, "min_readers": 2},  # controller, this client
        )
        controller = graph.start("controller", "gfvsi_testing.proportional_controller", {"i_ref_amplitude": 30.0})

        with GraphClient(graph.domain_id, collect=True) as client:
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            client.run_to(N_STEPS, 60.0, graph.first_death)
            client.spin_until(lambda: len(client.measurements) >= N_STEPS, 10.0, "every measurement")

            steps = [m.step for m in client.measurements]
            assert steps == list(range(N_STEPS))  # each step once, in order, none lost
            times = [m.t for m in client.measurements]
            assert times[-1] == pytest.approx((N_STEPS - 1) * params.ts, rel=1e-12)
            assert not any(m.tripped for m in client.measurements)
            # The loop did something physical: i_l tracks the 30 A reference (k_p = 10 V/A, 0.1 s).
            last_cycle = client.measurements[-round(1 / 60 / params.ts):]
            assert max(abs(m.i_l) for m in last_cycle) == pytest.approx(30.0, rel=0.25)
            assert all(math.isfinite(v) for m in client.measurements for v in m)

            os.killpg(controller.process.pid, signal.SIGKILL)
            controller.process.wait(10.0)
            client.set_parameters("inverter_plant", {"run_until_step": N_STEPS + 1000})
            client.spin_until(
                lambda: client.status is not None and client.status.tripped == 1.0, 10.0 + WATCHDOG_S,
                "the watchdog trip in the plant's status",
            )
            client.spin_until(lambda: "watchdog" in client.trip_reason, 5.0, "the trip reason")
            client.spin_until(lambda: client.measurements[-1].tripped == 1.0, 5.0, "a measurement with tripped = 1")
            assert client.status is not None and client.status.held == 1.0  # it holds for good
            # Commands already in flight when the controller died still count; the plant stops at the first
            # missing one and publishes that step's sample with tripped = 1.
            assert "no voltage command for step" in client.trip_reason
            assert plant.alive()
            stopped_at = client.status.step
            assert N_STEPS <= stopped_at <= N_STEPS + 3
            assert [m.step for m in client.measurements] == list(range(stopped_at + 1))
        assert "watchdog" in plant.log_path.read_text()
    assert not graph.processes[0].alive() and not graph.processes[1].alive()
