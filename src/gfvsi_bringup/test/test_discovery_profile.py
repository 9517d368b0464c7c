"""The Fast DDS discovery profile every graph process gets: shipped, long enough, and not forced on a user.

What it buys (start-up 1.4-1.6 s composed, 1.8-2.9 s separate, against 4.1 s half of the time without) is a wall-clock
figure: ``make bench`` reports it (``startup_s``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from gfvsi_bringup.processes import PROFILES_VARIABLE, discovery_profile, graph_environment

NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
PERIODIC_ANNOUNCEMENT_S = 3.0  # Fast DDS's default participant announcement period after the initial ones


def test_the_graph_processes_get_the_shipped_profile_unless_the_user_has_one(monkeypatch) -> None:
    monkeypatch.delenv(PROFILES_VARIABLE, raising=False)
    assert graph_environment(7)[PROFILES_VARIABLE] == str(discovery_profile())
    monkeypatch.setenv(PROFILES_VARIABLE, "/etc/my_fastdds.xml")
    assert graph_environment(7)[PROFILES_VARIABLE] == "/etc/my_fastdds.xml"


def test_the_initial_announcements_outlast_the_periodic_round() -> None:
    # A participant that starts after an existing one's initial announcements waits for that one's next periodic
    # announcement (measured: 2.3-3.6 s); announcing for longer than a period covers every node's start instead.
    root = ET.parse(discovery_profile()).getroot()
    participant = root.find("dds:profiles/dds:participant", NS)
    assert participant is not None and participant.get("is_default_profile") == "true"
    announcements = participant.find("dds:rtps/dds:builtin/dds:discovery_config/dds:initialAnnouncements", NS)
    count = int(announcements.find("dds:count", NS).text)
    period = announcements.find("dds:period", NS)
    period_s = int(period.find("dds:sec", NS).text) + int(period.find("dds:nanosec", NS).text) * 1e-9
    assert period_s <= 0.1 and count * period_s > PERIODIC_ANNOUNCEMENT_S
