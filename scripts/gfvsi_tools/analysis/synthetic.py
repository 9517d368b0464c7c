"""Write synthetic gfvsi bags with rosbags, for tests and the benchmark.

The layout is the graph's (``gfvsi_interfaces.wire``): each per-step topic is a
``std_msgs/msg/Float64MultiArray`` with the field names in ``layout.dim[0].label``. As in a real run, every message
is stamped with the simulated time of its step (``gfvsi_interfaces.schema.sim_time_ns``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from gfvsi_interfaces.schema import sim_time_ns
from inverter_plant import SystemParameters, load_parameters

from .bag_reader import COMMAND, KNOWN_FIELDS, MEASUREMENT, REFERENCE
from .mcap_bulk import ARRAY_TYPE

_STORAGE = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


def write_topics(
    path: str | Path,
    topics: dict[str, tuple[str, np.ndarray]],
    *,
    ts: float | None = None,
    storage: str = "mcap",
    clock: bool = True,
    stamp_offset_steps: dict[str, int] | None = None,
) -> Path:
    """Write per-step Float64MultiArray topics (and ``/clock``) into a new rosbag2 bag.

    Parameters
    ----------
    path : str or Path
        Bag directory to create (must not exist).
    topics : dict of str to (str, ndarray)
        Topic -> (comma-separated labels, values of shape (n_messages, n_values)); labels are written as given, so
        malformed bags can be made too. A topic with zero rows gets a connection but no messages.
    ts : float, optional
        Control period, s; a message whose ``step`` (first value) is k is stamped k * ts. Default: the shipped
        system file's.
    storage : str
        ``mcap`` or ``sqlite3``.
    clock : bool
        Also write ``/clock`` at every step of the first topic.
    stamp_offset_steps : dict of str to int, optional
        Per-topic shift of the bag timestamps, in steps (none by default), for bags of other recorders.

    Returns
    -------
    Path
        The bag directory.
    """
    typestore = get_typestore(Stores.ROS2_JAZZY)
    array = typestore.types[ARRAY_TYPE]
    layout = typestore.types["std_msgs/msg/MultiArrayLayout"]
    dim = typestore.types["std_msgs/msg/MultiArrayDimension"]
    clock_type = typestore.types["rosgraph_msgs/msg/Clock"]
    time_type = typestore.types["builtin_interfaces/msg/Time"]
    offsets = stamp_offset_steps or {}
    ts = load_parameters().ts if ts is None else ts
    path = Path(path)
    with Writer(path, version=9, storage_plugin=_STORAGE[storage]) as writer:
        clock_con = writer.add_connection("/clock", clock_type.__msgtype__, typestore=typestore) if clock else None
        messages: list[tuple[int, Any, Any]] = []
        for topic, (labels, values) in topics.items():
            con = writer.add_connection(topic, ARRAY_TYPE, typestore=typestore)
            values = np.atleast_2d(np.asarray(values, dtype=np.float64)) if len(values) else np.zeros((0, 1))
            for row in values:
                msg = array(layout=layout(dim=[dim(label=labels, size=row.size, stride=row.size)], data_offset=0),
                            data=row)
                stamp = sim_time_ns(round(row[0]) + offsets.get(topic, 0), ts)
                messages.append((max(stamp, 0), con, typestore.serialize_cdr(msg, ARRAY_TYPE)))
        if clock_con is not None and topics:
            _, values = next(iter(topics.values()))
            for row in np.atleast_2d(values) if len(values) else []:
                ns = sim_time_ns(round(row[0]), ts)
                msg = clock_type(clock=time_type(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))
                messages.append((ns, clock_con, typestore.serialize_cdr(msg, clock_type.__msgtype__)))
        for stamp, con, raw in sorted(messages, key=lambda m: m[0]):
            writer.write(con, stamp, raw)
    return path


def write_run_bag(
    path: str | Path,
    *,
    i_inv: np.ndarray,
    v_pcc: np.ndarray,
    i_ref: np.ndarray,
    tripped: np.ndarray | None = None,
    v_inv: np.ndarray | None = None,
    controller: int = 0,
    ts: float | None = None,
    storage: str = "mcap",
    system: SystemParameters | None = None,
) -> Path:
    """Write a well-formed gfvsi bag from per-step signals (all of shape (n,), step k sampled at t = k * ts).

    Fields the caller does not give are written as zeros (``i_l`` = ``i_inv``, ``v_c`` = ``v_th`` = ``v_pcc``); the
    reference's phase, RMS voltage and frequency are the nominal ones of ``system`` (default: the shipped system
    file), ``ts`` its period unless given.
    """
    params = system if system is not None else load_parameters()
    ts = params.ts if ts is None else ts
    n = len(i_inv)
    step = np.arange(n, dtype=np.float64)
    t = step * ts
    zeros = np.zeros(n)
    meas_cols = {
        "step": step, "t": t, "i_inv": i_inv, "v_pcc": v_pcc, "i_l": i_inv, "v_c": v_pcc, "v_th": v_pcc,
        "l_th": zeros, "r_th": zeros, "tripped": zeros if tripped is None else np.asarray(tripped, dtype=float),
    }
    ref_cols = {"step": step, "t": t, "i_ref": i_ref, "theta": (params.omega0 * t) % (2 * np.pi),
                "v_rms": zeros + params.v_rms, "freq": zeros + params.f0}
    cmd_cols = {"step": step, "t": t, "v_inv": v_pcc if v_inv is None else v_inv, "controller": zeros + controller}
    topics = {
        topic: (",".join(KNOWN_FIELDS[topic]), np.column_stack([cols[f] for f in KNOWN_FIELDS[topic]]))
        for topic, cols in ((MEASUREMENT, meas_cols), (REFERENCE, ref_cols), (COMMAND, cmd_cols))
    }
    return write_topics(path, topics, ts=ts, storage=storage)


def write_scenario(run_dir: str | Path, scenario: dict[str, Any]) -> Path:
    """Write ``<run_dir>/scenario.yaml`` as the scenario runner does."""
    path = Path(run_dir) / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario, sort_keys=False), encoding="utf-8")
    return path
