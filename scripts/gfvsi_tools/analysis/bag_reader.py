"""Read a gfvsi rosbag2 bag (MCAP or sqlite3) into step-aligned numpy arrays.

Fields are found by the comma-separated labels in ``layout.dim[0].label`` (:mod:`gfvsi_interfaces.schema`), never by
position. A graph run in a namespace (``/inv1/inverter/measurement``) is read the same way; a bag holding several
namespaces needs ``namespace``. A bag whose required topics or labels are missing, whose labels are unknown, or
that holds no messages is refused with a :class:`BagFormatError` that says which.

An MCAP bag's per-step topics are read a chunk at a time (:mod:`.mcap_bulk`: their fixed CDR layout decoded with
numpy, >1 M messages/s); anything else (a sqlite3 bag, a topic of another layout, the other message types) is
deserialised by rosbags, with the same result, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError

from gfvsi_interfaces import schema

from .mcap_bulk import ARRAY_TYPE, Topic, read_mcap

# Topics in the root namespace; a namespaced graph's are these with its namespace in front.
MEASUREMENT = "/" + schema.MEASUREMENT_TOPIC
REFERENCE = "/" + schema.REFERENCE_TOPIC
COMMAND = "/" + schema.COMMAND_TOPIC
ROSOUT = "/rosout"
LOG_TYPE = "rcl_interfaces/msg/Log"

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


@dataclass
class RecordedTopic:
    """The messages of one recorded topic, in bag-time order.

    Attributes
    ----------
    msgtype : str
        ROS message type.
    log_time_ns : ndarray of int64
        Bag time of each message, ns.
    label, values : str and ndarray, or None
        A labelled array topic of one layout read in place: its label and the (n_messages, n_fields) values.
    messages : list or None
        Otherwise the messages as rosbags deserialises them.
    """

    msgtype: str
    log_time_ns: np.ndarray
    label: str | None = None
    values: np.ndarray | None = None
    messages: list[Any] | None = None


def read_topics(path: str | Path, select: Callable[[dict[str, str]], set[str]]) -> dict[str, RecordedTopic]:
    """Read the topics of a bag that ``select`` picks from every recorded ``{topic: message type}``.

    MCAP bags are read in bulk (:func:`.mcap_bulk.read_mcap`), other storage with rosbags' ``AnyReader``; a topic
    not read in place is deserialised by rosbags (the Jazzy type store). Every selected topic is in the result,
    those without messages too.

    Raises
    ------
    BagFormatError
        If the bag cannot be read.
    """
    bag = resolve_bag_path(path)
    try:
        bulk = read_mcap(bag)
    except (McapError, OSError, ValueError, IndexError) as err:
        raise BagFormatError(f"{bag}: not a readable rosbag2 bag: {err}") from err
    if bulk is not None:
        wanted = select({name: topic.msgtype for name, topic in bulk.items()})
        out = {name: RecordedTopic(bulk[name].msgtype, bulk[name].log_time_ns, bulk[name].label, bulk[name].values)
               for name in wanted if bulk[name].raw is None}
        rest = {name: bulk[name] for name in wanted if bulk[name].raw is not None}
        if rest:
            out |= _deserialise(bag, rest)
        return out
    # rosbags only from here on: it and its type store take ~0.5 s to load
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    try:
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            wanted = select({c.topic: c.msgtype for c in reader.connections})
            stamps: dict[str, list[int]] = {name: [] for name in wanted}
            messages_of: dict[str, list[Any]] = {name: [] for name in wanted}
            types = {c.topic: c.msgtype for c in reader.connections}
            for con, stamp, raw in reader.messages(connections=[c for c in reader.connections if c.topic in wanted]):
                stamps[con.topic].append(stamp)
                messages_of[con.topic].append(reader.deserialize(raw, con.msgtype))
    except (AnyReaderError, FileNotFoundError) as err:
        raise BagFormatError(f"{bag}: not a readable rosbag2 bag: {err}") from err
    return {name: RecordedTopic(types[name], np.asarray(stamps[name], dtype=np.int64), messages=messages_of[name])
            for name in wanted}


def _deserialise(bag: Path, topics: dict[str, Topic]) -> dict[str, RecordedTopic]:
    """Return the topics the bulk reader kept raw, each message deserialised by rosbags (the Jazzy type store)."""
    from rosbags.serde import SerdeError
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    try:
        return {name: RecordedTopic(topic.msgtype, topic.log_time_ns,
                                    messages=[typestore.deserialize_cdr(raw, topic.msgtype) for raw in topic.raw or []])
                for name, topic in topics.items()}
    except (SerdeError, KeyError) as err:
        raise BagFormatError(f"{bag}: not a readable rosbag2 bag: {err}") from err


def _rows(recorded: RecordedTopic, topic: str, bag: Path) -> tuple[tuple[str, ...], np.ndarray]:
    """Return the labels and the (n_messages, n_labels) values of a per-step topic, each message's labels checked."""
    if recorded.values is not None:
        assert recorded.label is not None
        return _parse_labels(recorded.label, topic, bag, 0), recorded.values
    rows: list[np.ndarray] = []
    labels: tuple[str, ...] = ()
    raw_label = ""
    for index, msg in enumerate(recorded.messages or []):
        dims = msg.layout.dim
        if not dims:
            raise BagFormatError(f"{bag}: {topic} message {index} has no layout.dim, so no field labels")
        label = dims[0].label
        if index == 0:
            labels, raw_label = _parse_labels(label, topic, bag, index), label
        elif label != raw_label:
            _parse_labels(label, topic, bag, index)
            raise BagFormatError(f"{bag}: {topic} labels change at message {index} ({raw_label!r} -> {label!r})")
        data = np.asarray(msg.data, dtype=np.float64)
        if data.size != len(labels):
            raise BagFormatError(f"{bag}: {topic} message {index} has {data.size} values for {len(labels)} labels")
        rows.append(data)
    return labels, np.vstack(rows) if rows else np.zeros((0, len(labels)))


def _read_tables(recorded: dict[str, RecordedTopic], bag: Path, names: dict[str, str]) -> dict[str, TopicTable]:
    """Return the per-step topics ``names`` (name in the bag -> root-namespace name) as tables keyed by the latter."""
    tables = {}
    for name, topic in names.items():
        if not len(recorded[name].log_time_ns):
            continue
        labels, matrix = _rows(recorded[name], topic, bag)
        columns = {label: matrix[:, j] for j, label in enumerate(labels)}
        step = np.rint(columns["step"]).astype(np.int64)
        order = np.argsort(step, kind="stable")
        columns = {label: col[order] for label, col in columns.items()}
        columns["step"] = step[order]
        duplicates = np.flatnonzero(np.diff(columns["step"]) == 0)
        if duplicates.size:
            raise BagFormatError(
                f"{bag}: {topic} has {duplicates.size} duplicate step(s), "
                f"first at step {columns['step'][duplicates[0]]}"
            )
        tables[topic] = TopicTable(topic, columns)
    return tables


def _read_trip_log(recorded: RecordedTopic) -> list[LogLine]:
    lines = []
    for msg in recorded.messages or []:
        text = str(msg.msg)
        if "trip" in text.lower():
            stamp = msg.stamp
            lines.append(LogLine(stamp.sec + 1e-9 * stamp.nanosec, str(msg.name), text))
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
    names: dict[str, str] = {}  # per-step topic in the bag -> its root-namespace name

    def select(recorded: dict[str, str]) -> set[str]:
        if not recorded:
            raise BagFormatError(f"{bag}: the bag is empty (no topics); was the recorder started?")
        prefix = _namespace(bag, set(recorded), namespace)
        names.update({prefix + topic: topic for topic in KNOWN_FIELDS if prefix + topic in recorded})
        present = set(names.values()) | set(recorded)
        missing = [t for t in REQUIRED_TOPICS if t not in present]
        if missing:
            raise BagFormatError(
                f"{bag}: missing topic(s) {', '.join(missing)} (found: {', '.join(sorted(present))}); "
                "record every graph topic with the gfvsi recorder"
            )
        for name in names:
            if recorded[name] != ARRAY_TYPE:
                raise BagFormatError(f"{bag}: topic {name} has type {recorded[name]}, expected {ARRAY_TYPE}")
        return set(names) | ({ROSOUT} if recorded.get(ROSOUT) == LOG_TYPE else set())

    recorded = read_topics(bag, select)
    storage = _storage_name(bag)
    tables = _read_tables(recorded, bag, names)
    trip_log = _read_trip_log(recorded[ROSOUT]) if ROSOUT in recorded else []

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
        from gfvsi_common import registry  # here: the presets' modules load only for a bag with commands

        by_id = {row.command_id: row.name for row in registry.rows()}
        ids = np.unique(np.rint(cmd.columns["controller"]).astype(int))
        names = [by_id.get(int(i), f"id{int(i)}") for i in ids]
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
