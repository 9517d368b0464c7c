"""A group of parameter changes (one scenario event time, one node) is applied atomically over the real services:
all of it or, with the node's reason, none; a name the node does not have is named."""

from __future__ import annotations

from pathlib import Path

import pytest

from gfvsi_bringup.graph_client import GraphClient, GraphError
from gfvsi_bringup.processes import Graph

pytestmark = pytest.mark.graph


def test_a_set_with_one_bad_value_changes_nothing_and_an_unknown_name_is_named(tmp_path: Path) -> None:
    with Graph(tmp_path, udp_only=True) as graph:
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0})
        with GraphClient(graph.domain_id) as client:
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            with pytest.raises(GraphError, match=r"rejected l_th = 0\.0002, r_th = -1\.0 \(none was applied\)"):
                client.set_parameters("inverter_plant", {"l_th": 2e-4, "r_th": -1.0})
            assert client.get_parameters("inverter_plant")["l_th"] == 0.0
            with pytest.raises(GraphError, match=r"it has no parameter\(s\) \['l_thevenin'\]"):
                client.set_parameters("inverter_plant", {"l_th": 2e-4, "l_thevenin": 1e-3})
            client.set_parameters("inverter_plant", {"l_th": 2e-4, "r_th": 0.01})
            values = client.get_parameters("inverter_plant")
            assert (values["l_th"], values["r_th"]) == (2e-4, 0.01)
