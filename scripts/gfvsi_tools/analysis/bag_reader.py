"""Read a gfvsi rosbag2 bag (MCAP or sqlite3) into step-aligned numpy arrays.

Fields are found by the comma-separated labels in ``layout.dim[0].label`` (:mod:`gfvsi_interfaces.schema`), never by
position. A graph run in a namespace (``/inv1/inverter/measurement``) is read the same way; a bag holding several
namespaces needs ``namespace``. A bag whose required topics or labels are missing, whose labels are unknown, or
that holds no messages is refused with a :class:`BagFormatError` that says which.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.typesys import Stores, get_typestore

from gfvsi_interfaces import schema

# Topics in the root namespace; a namespaced graph's are these with its namespace in front.
MEASUREMENT = "/" + schema.MEASUREMENT_TOPIC
REFERENCE = "/" + schema.REFERENCE_TOPIC
COMMAND = "/" + schema.COMMAND_TOPIC
ROSOUT = "/rosout"
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"

#: Every label each per-step topic may carry; a label outside this set is refused.
KNOWN_FIELDS: dict[str, tuple[str, ...]] = {
    MEASUREMENT: schema.Measurement._fields,
    REFERENCE: schema.Reference._fields,
    COMMAND: schema.Command._fields,
}
#: Labels the analysis needs, per topic; the first two topics must be present, the command topic is optional.
NEEDED_FIELDS: dict[str, tuple[str, ...]] = {
    MEASUREMENT: ("step", "t", "i_inv", "v_pcc", "tripped"),
    REFERENCE: ("step", "t", "i_ref"),
    COMMAND: ("step", "t", "v_inv", "controller"),
}
REQUIRED_TOPICS = (MEASUREMENT, REFERENCE)
CONTROLLER_NAMES = schema.CONTROLLER_NAMES


class BagFormatError(ValueError):
    """A bag cannot be analysed; the message says what is missing or wrong and what to do."""


@dataclass(frozen=True)
class TopicTable:
    """One per-step topic as columns, sorted by ``step``.

    Attributes
    ----------
    topic : str
        Topic name.
    columns : dict of str to ndarray
        Column per label, each of shape (n_messages,); ``step`` is int64.
    """

    topic: str
    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        """Return the number of messages in the table."""
        return int(self.columns["step"].size)


@dataclass(frozen=True)
class LogLine:
    """A ``/rosout`` line about a trip: time (s, from the log stamp), node name and text."""

    t: float
    node: str
    text: str


@dataclass
class RunData:
    """Signals of one run aligned on the measurement steps.

    All arrays have shape (n_steps,). ``i_ref`` and ``v_inv`` are NaN at steps without a message on their topic.

    Attributes
    ----------
    bag : Path
        The bag directory.
    storage : str
        Storage plugin of the bag (``mcap`` or ``sqlite3``).
    step : ndarray of int64
        Control-period index, contiguous.
    t : ndarray
        Sample time of each step, s.
    ts : float
        Control period, s (from the ``t`` and ``step`` fields).
    i_inv, v_pcc, i_ref, v_inv : ndarray
        Grid-side current (A), PCC voltage (V), current reference for the same step (A), bridge voltage command (V).
    i_l : ndarray or None
        Inverter-side current (A), if recorded.
    tripped : ndarray of bool
        Protection state published by the plant.
    controller : str or None
        ``hinf`` or ``pr`` from the voltage-command topic, if recorded.
    trip_log : list of LogLine
        ``/rosout`` lines that mention a trip.
    notes : list of str
        Remarks on the data (unmatched steps, missing optional topics).
    """

    bag: Path
    storage: str
    step: np.ndarray
    t: np.ndarray
    ts: float
    i_inv: np.ndarray
    v_pcc: np.ndarray
    i_ref: np.ndarray
    v_inv: np.ndarray
    i_l: np.ndarray | None
    tripped: np.ndarray
    controller: str | None
    trip_log: list[LogLine] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def n_steps(self) -> int:
        """Number of measurement steps."""
        return int(self.step.size)


def resolve_bag_path(path: str | Path) -> Path:
    """Return the bag directory for ``path``: a bag directory, a run directory holding ``bag/``, or a bag file."""
    path = Path(path)
    if not path.exists():
        raise BagFormatError(f"{path}: no such file or directory; pass a rosbag2 bag directory (or a run directory)")
    if path.is_dir() and not (path / "metadata.yaml").exists() and (path / "bag" / "metadata.yaml").exists():
        return path / "bag"
    if path.is_file() and path.suffix in {".mcap", ".db3"}:
        return path.parent
    return path


def _parse_labels(label: str, topic: str, bag: Path, index: int) -> tuple[str, ...]:
    names = tuple(x.strip() for x in label.split(","))
    known = KNOWN_FIELDS[topic]
    unknown = [x for x in names if x not in known]
    if unknown:
        raise BagFormatError(
            f"{bag}: {topic} message {index} has unknown label(s) {', '.join(repr(x) for x in unknown)} "
            f"(known: {', '.join(known)}); the bag was not written by this version of gfvsi"
        )
    lacking = [x for x in NEEDED_FIELDS[topic] if x not in names]
    if lacking:
        raise BagFormatError(
            f"{bag}: {topic} message {index} lacks needed label(s) {', '.join(lacking)} (has: {label!r})"
        )
    if len(set(names)) != len(names):
        raise BagFormatError(f"{bag}: {topic} message {index} repeats a label: {label!r}")
    return names


def _read_tables(reader: AnyReader, bag: Path, names: dict[str, str]) -> dict[str, TopicTable]:
    """Read the per-step topics ``names`` (name in the bag -> root-namespace name) as tables keyed by the latter."""
    topics = list(names.values())
    connections = [c for c in reader.connections if c.topic in names]
    for con in connections:
        if con.msgtype != ARRAY_TYPE:
            raise BagFormatError(f"{bag}: topic {con.topic} has type {con.msgtype}, expected {ARRAY_TYPE}")
    rows: dict[str, list[np.ndarray]] = {topic: [] for topic in topics}
    labels: dict[str, tuple[str, ...]] = {}
    raw_labels: dict[str, str] = {}
    for con, _stamp, raw in reader.messages(connections=connections):
        msg = reader.deserialize(raw, con.msgtype)
        topic = names[con.topic]
        index = len(rows[topic])
        dims = msg.layout.dim  # type: ignore[attr-defined]
        if not dims:
            raise BagFormatError(f"{bag}: {topic} message {index} has no layout.dim, so no field labels")
        label = dims[0].label
        if topic not in labels:
            labels[topic] = _parse_labels(label, topic, bag, index)
            raw_labels[topic] = label
        elif label != raw_labels[topic]:
            _parse_labels(label, topic, bag, index)
            raise BagFormatError(
                f"{bag}: {topic} labels change at message {index} ({raw_labels[topic]!r} -> {label!r})"
            )
        data = np.asarray(msg.data, dtype=np.float64)  # type: ignore[attr-defined]
        if data.size != len(labels[topic]):
            raise BagFormatError(
                f"{bag}: {topic} message {index} has {data.size} values for {len(labels[topic])} labels"
            )
        rows[topic].append(data)

    tables = {}
    for topic, topic_rows in rows.items():
        if not topic_rows:
            continue
        matrix = np.vstack(topic_rows)
        columns = {name: matrix[:, j] for j, name in enumerate(labels[topic])}
        step = np.rint(columns["step"]).astype(np.int64)
        order = np.argsort(step, kind="stable")
        columns = {name: col[order] for name, col in columns.items()}
        columns["step"] = step[order]
        duplicates = np.flatnonzero(np.diff(columns["step"]) == 0)
        if duplicates.size:
            raise BagFormatError(
                f"{bag}: {topic} has {duplicates.size} duplicate step(s), "
                f"first at step {columns['step'][duplicates[0]]}"
            )
        tables[topic] = TopicTable(topic, columns)
    return tables


def _read_trip_log(reader: AnyReader) -> list[LogLine]:
    lines = []
    connections = [c for c in reader.connections if c.topic == ROSOUT and c.msgtype == "rcl_interfaces/msg/Log"]
    for con, _stamp, raw in reader.messages(connections=connections):
        msg = reader.deserialize(raw, con.msgtype)
        text = str(msg.msg)  # type: ignore[attr-defined]
        if "trip" in text.lower():
            stamp = msg.stamp  # type: ignore[attr-defined]
            lines.append(LogLine(stamp.sec + 1e-9 * stamp.nanosec, str(msg.name), text))  # type: ignore[attr-defined]
    return lines


def _align(table: TopicTable | None, name: str, step: np.ndarray) -> np.ndarray:
    """Values of column ``name`` of ``table`` at ``step`` (matched by the step field), NaN where absent."""
    out = np.full(step.shape, np.nan)
    if table is None:
        return out
    src_step = table.columns["step"]
    pos = np.searchsorted(src_step, step)
    pos_clipped = np.minimum(pos, src_step.size - 1)
    hit = src_step[pos_clipped] == step
    out[hit] = table.columns[name][pos_clipped[hit]]
    return out


def read_run(path: str | Path, *, default_ts: float | None = None, namespace: str | None = None) -> RunData:
    """Read a gfvsi bag into a :class:`RunData`.

    Parameters
    ----------
    path : str or Path
        Bag directory (``metadata.yaml`` plus ``.mcap`` or ``.db3``), its storage file, or a run directory
        holding ``bag/``.
    default_ts : float, optional
        Control period (s) to assume when the bag holds a single step; defaults to Table I's 1/f_sw.
    namespace : str, optional
        The graph's namespace (e.g. ``/inv1``); found from the topics when the bag holds one graph.

    Returns
    -------
    RunData

    Raises
    ------
    BagFormatError
        If the bag cannot be opened, lacks a required topic or label, has unknown labels, or is empty.
    """
    bag = resolve_bag_path(path)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    try:
        with AnyReader([bag], default_typestore=typestore) as reader:
            recorded = {c.topic for c in reader.connections}
            storage = _storage_name(bag)
            if not recorded:
                raise BagFormatError(f"{bag}: the bag is empty (no topics); was the recorder started?")
            prefix = _namespace(bag, recorded, namespace)
            names = {prefix + topic: topic for topic in KNOWN_FIELDS if prefix + topic in recorded}
            present = set(names.values()) | recorded
            missing = [t for t in REQUIRED_TOPICS if t not in present]
            if missing:
                raise BagFormatError(
                    f"{bag}: missing topic(s) {', '.join(missing)} (found: {', '.join(sorted(present))}); "
                    "record every graph topic with the gfvsi recorder"
                )
            tables = _read_tables(reader, bag, names)
            trip_log = _read_trip_log(reader) if ROSOUT in present else []
    except (AnyReaderError, FileNotFoundError) as err:
        raise BagFormatError(f"{bag}: not a readable rosbag2 bag: {err}") from err

    empty = [t for t in REQUIRED_TOPICS if t not in tables]
    if empty:
        raise BagFormatError(f"{bag}: the bag is empty: no messages on {', '.join(empty)}")
    return _assemble(bag, storage, tables, trip_log, default_ts)


def _namespace(bag: Path, recorded: set[str], namespace: str | None) -> str:
    """Return the namespace prefix of the graph in the bag (``""`` for the root namespace)."""
    if namespace is not None:
        return namespace.rstrip("/")
    found = sorted(topic[: -len(MEASUREMENT)] for topic in recorded if topic.endswith(MEASUREMENT))
    if len(found) > 1:
        raise BagFormatError(f"{bag}: the bag holds the graphs of several namespaces {found}; say which one "
                             "(namespace=..., analyze_bag --namespace)")
    return found[0] if found else ""


def _storage_name(bag: Path) -> str:
    if any(bag.glob("*.mcap")) or bag.suffix == ".mcap":
        return "mcap"
    if any(bag.glob("*.db3")) or bag.suffix == ".db3":
        return "sqlite3"
    return "unknown"


def _assemble(
    bag: Path, storage: str, tables: dict[str, TopicTable], trip_log: list[LogLine], default_ts: float | None
) -> RunData:
    meas = tables[MEASUREMENT].columns
    step = meas["step"]
    gaps = np.flatnonzero(np.diff(step) != 1)
    if gaps.size:
        first = gaps[0]
        raise BagFormatError(
            f"{bag}: {MEASUREMENT} is not contiguous: {int(np.sum(np.diff(step)[gaps] - 1))} step(s) missing, "
            f"first gap after step {step[first]}; the recorder dropped messages, re-record the run"
        )
    t = meas["t"]
    if step.size > 1:
        ts = float((t[-1] - t[0]) / (step[-1] - step[0]))
    else:
        if default_ts is None:
            from inverter_plant import load_parameters

            default_ts = load_parameters().ts
        ts = float(default_ts)
    if not ts > 0:
        raise BagFormatError(f"{bag}: {MEASUREMENT} time does not increase with step (Ts = {ts} s)")

    notes: list[str] = []
    ref = tables[REFERENCE]
    i_ref = _align(ref, "i_ref", step)
    unmatched = int(np.count_nonzero(np.isnan(i_ref)))
    if unmatched:
        notes.append(f"{unmatched} measurement step(s) have no current reference; tracking error skips them")
    cmd = tables.get(COMMAND)
    controller = None
    if cmd is None:
        notes.append(f"no messages on {COMMAND}; controller and saturation unknown from the bag")
    else:
        ids = np.unique(np.rint(cmd.columns["controller"]).astype(int))
        names = [CONTROLLER_NAMES.get(int(i), f"id{int(i)}") for i in ids]
        controller = "+".join(names)
    i_l = meas.get("i_l")
    return RunData(
        bag=bag,
        storage=storage,
        step=step,
        t=t,
        ts=ts,
        i_inv=meas["i_inv"],
        v_pcc=meas["v_pcc"],
        i_ref=i_ref,
        v_inv=_align(cmd, "v_inv", step),
        i_l=i_l,
        tripped=meas["tripped"] > 0.5,
        controller=controller,
        trip_log=trip_log,
        notes=notes,
    )
