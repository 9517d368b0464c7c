"""Two real node processes over DDS: the plant and the proportional test controller in lockstep."""

from __future__ import annotations

import math
import os
import signal
import time
from pathlib import Path

import pytest
from std_msgs.msg import Float64MultiArray

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.processes import Graph
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from gfvsi_testing.waits import spin_until_collected
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph

N_STEPS = 2000
WATCHDOG_S = 1.5
LEASE_S = 20.0  # Fast DDS's default participant lease (rtps/attributes/RTPSParticipantAttributes.h)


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
            spin_until_collected(client, lambda: len(client.measurements) >= N_STEPS, "every measurement")

            steps = [m.step for m in client.measurements]
            assert steps == list(range(N_STEPS))  # each step once, in order, none lost
            times = [m.t for m in client.measurements]
            assert times[-1] == pytest.approx((N_STEPS - 1) * params.ts, rel=1e-12)
            assert not any(m.tripped for m in client.measurements)
            # The loop did something physical: i_l tracks the 30 A reference (k_p = 10 V/A, 0.1 s).
            last_cycle = client.measurements[-round(1 / 60 / params.ts):]
            assert max(abs(m.i_l) for m in last_cycle) == pytest.approx(30.0, rel=0.25)
            assert all(math.isfinite(v) for m in client.measurements for v in m)

            # SIGKILL: no goodbye on DDS, so the plant sees the controller go only when its participant's lease
            # runs out (Fast DDS's default, 20 s, checked against its last announcement, every 3 s).
            os.killpg(controller.process.pid, signal.SIGKILL)
            controller.process.wait(10.0)
            client.set_parameters("inverter_plant", {"run_until_step": N_STEPS + 1000})
            client.spin_until(
                lambda: client.status is not None and client.status.tripped == 1.0, LEASE_S + WATCHDOG_S + 10.0,
                "the watchdog trip in the plant's status",
            )
            client.spin_until(lambda: "watchdog" in client.trip_reason, 5.0, "the trip reason")
            client.spin_until(lambda: client.measurements[-1].tripped == 1.0, 5.0, "a measurement with tripped = 1")
            assert client.status is not None and client.status.held == 1.0  # it holds for good
            # Commands already in flight when the controller died still count; the plant stops at the first
            # missing one and publishes that step's sample with tripped = 1.
            assert "no voltage command for step" in client.trip_reason and "a controller has gone" in client.trip_reason
            assert plant.alive()
            stopped_at = client.status.step
            assert N_STEPS <= stopped_at <= N_STEPS + 3
            assert [m.step for m in client.measurements] == list(range(stopped_at + 1))
        assert "watchdog" in plant.log_path.read_text()
    assert not graph.processes[0].alive() and not graph.processes[1].alive()


def test_the_plant_waits_for_a_slow_controller_trips_when_it_goes_and_fails_a_start_up_without_one(
        tmp_path: Path) -> None:
    # This client is the controller: it sends each command by hand, late, then leaves.
    with Graph(tmp_path, udp_only=True) as graph:
        plant = graph.start("plant", "inverter_plant.plant_node", {
            "run_until_step": 0, "watchdog_timeout": 0.5, "startup_timeout": 5.0, "min_readers": 1})
        with GraphClient(graph.domain_id, collect=True) as client:
            publisher = client.node.create_publisher(Float64MultiArray, io.COMMAND_TOPIC, wire.STEP_QOS)
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            client.spin_until(lambda: publisher.get_subscription_count() >= 2, 30.0, "the plant to match the "
                              "command publisher", graph.first_death)  # the plant and this client's own reader
            client.set_parameters("inverter_plant", {"run_until_step": 3})
            client.spin_until(lambda: len(client.measurements) == 2, 10.0, "the samples of steps 0 and 1")

            def late(step: int) -> None:
                """Wait 3 watchdog time-outs (the first command: within the start-up limit), then answer ``step``."""
                waited = time.monotonic()
                client.spin_until(lambda: time.monotonic() - waited > 1.5, 5.0, "the wait")
                assert client.trip_reason == "" and len(client.measurements) == step + 2
                publisher.publish(wire.COMMAND.encode(io.Command(step, client.measurements[step].t, 0.0, -1.0)))

            late(0)
            client.spin_until(lambda: len(client.measurements) == 3, 10.0, "the sample of step 2")
            late(1)  # a live controller late beyond the watchdog: the plant waits
            client.spin_until(lambda: client.held_at(3), 10.0, "the plant to hold at step 3", graph.first_death)
            assert not any(m.tripped for m in client.measurements)
            assert "still matched (slow, not dead), so the plant waits" in plant.log_path.read_text()

            client.set_parameters("inverter_plant", {"run_until_step": 10})
            client.spin_until(lambda: len(client.measurements) == 4, 10.0, "the sample of step 3")
            client.node.destroy_publisher(publisher)  # the controller goes (a clean exit: unmatched at once)
            client.spin_until(lambda: "a controller has gone" in client.trip_reason, 10.0, "the watchdog trip")
            assert client.trip_reason.startswith("watchdog: no voltage command for step 2")

    with Graph(tmp_path / "start-up", udp_only=True) as graph:
        plant = graph.start("plant", "inverter_plant.plant_node", {
            "run_until_step": 0, "watchdog_timeout": 0.5, "startup_timeout": 2.0, "min_readers": 1})
        with GraphClient(graph.domain_id, collect=True) as client:
            publisher = client.node.create_publisher(Float64MultiArray, io.COMMAND_TOPIC, wire.STEP_QOS)
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            # Read before the request: the plant starts its start-up clock only once it has the request, so at least
            # 2 s pass from here to the failure (read after the reply, a slow reply made it 1.998 s under load).
            released = time.monotonic()
            client.set_parameters("inverter_plant", {"run_until_step": -1})
            client.spin_until(lambda: client.trip_reason != "", 15.0, "the start-up failure", graph.first_death)
            # Not before the start-up limit, although the watchdog's time-out had passed long before.
            assert time.monotonic() - released > 2.0
            assert client.trip_reason.startswith(f"{io.STARTUP_FAILED}: no voltage command for step 0 within 2 s")
            client.spin_until(lambda: client.status is not None and client.status.held == 1.0, 5.0, "the hold")
            assert client.status is not None and client.status.tripped == 0.0  # not a trip: the bridge never ran
            assert [m.step for m in client.measurements] == [0, 1] and not any(m.tripped for m in client.measurements)
            assert plant.alive()
