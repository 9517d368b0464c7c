"""A recorded run as tables: one :class:`pandas.DataFrame` per topic, and ``bag_export`` to Parquet or CSV.

A labelled topic (``std_msgs/Float64MultiArray`` with its field names in ``layout.dim[0].label``,
:mod:`gfvsi_interfaces.schema`) becomes one column per label, in the label's order, one row per message, sorted by
``step``; ``step`` is int64, the ``tripped`` flag bool, every other field float64 in SI units (the README's topic
table). The other topics keep their bag time: ``clock`` has ``clock_ns`` (simulated time, ns from step 0),
``inverter/trip_reason`` has ``bag_time_ns`` and ``reason``, ``/rosout`` has ``bag_time_ns``, ``stamp_ns`` (the
node's clock, ns), ``level``, ``name``, ``msg``, ``file``, ``function``, ``line``. Topics without messages are left out.

A bag that holds fewer messages than it says is read all the same, with an :class:`IncompleteRunWarning` naming
the shortfall: fewer than its ``metadata.yaml`` lists for a topic, or fewer measurements than the steps of the
``run.json`` beside it.

Typical use (a notebook)::

    from gfvsi_tools import read_run
    tables = read_run("runs/20260101-120000/case3-hinf")
    tables["/inverter/measurement"].plot(x="t", y="i_inv")
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, get_type_hints

import numpy as np
import pandas as pd
import yaml

from gfvsi_common.outdir import OutputDirError, claim_output_dir
from gfvsi_interfaces import schema

from .analysis.bag_reader import BagFormatError, RecordedTopic, read_topics, resolve_bag_path
from .analysis.mcap_bulk import ARRAY_TYPE

__all__ = ["FORMATS", "IncompleteRunWarning", "export_run", "main", "read_run", "table_file_name"]


class IncompleteRunWarning(UserWarning):
    """A bag holds fewer messages than its metadata or its run record says."""

FORMATS = ("parquet", "csv")
#: The record of each labelled topic, by its name relative to the graph's namespace; it gives the columns' dtypes.
RECORDS: dict[str, type] = {
    schema.MEASUREMENT_TOPIC: schema.Measurement,
    schema.REFERENCE_TOPIC: schema.Reference,
    schema.COMMAND_TOPIC: schema.Command,
    schema.STATUS_TOPIC: schema.Status,
}
_DTYPES: dict[type, type] = {int: np.int64, bool: np.bool_, float: np.float64}


def _dtype(topic: str, label: str) -> type:
    """Return the column dtype of ``label`` on ``topic``: the schema record's annotation, float64 for others."""
    record = next((r for name, r in RECORDS.items() if topic.endswith("/" + name)), None)
    annotation = get_type_hints(record).get(label, float) if record is not None else float
    return _DTYPES.get(annotation, np.float64)


def _labelled(topic: str, recorded: RecordedTopic, bag: Path) -> pd.DataFrame:
    if recorded.values is not None:
        assert recorded.label is not None
        label, matrix = recorded.label, recorded.values
    else:
        rows = [(dims[0].label if (dims := m.layout.dim) else "", m.data) for m in recorded.messages or []]
        label = rows[0][0]
        for index, (other, _data) in enumerate(rows):
            if other != label:
                raise BagFormatError(f"{bag}: {topic} labels change at message {index} ({label!r} -> {other!r}); "
                                     "a table needs one layout per topic")
        try:
            matrix = np.asarray([data for _label, data in rows], dtype=np.float64)
        except ValueError:  # messages of different lengths
            matrix = np.zeros(0)
    names = label.split(",") if label else []
    if len(set(names)) != len(names) or "step" not in names:
        raise BagFormatError(f"{bag}: {topic} is labelled {label!r}: the labels must be distinct and include step")
    if matrix.ndim != 2 or matrix.shape[1] != len(names):
        raise BagFormatError(f"{bag}: {topic} messages do not all hold {len(names)} values for the labels {label!r}")
    frame = pd.DataFrame({name: matrix[:, j] for j, name in enumerate(names)})
    frame["step"] = np.rint(frame["step"]).astype(np.int64)
    for name in names:
        dtype = _dtype(topic, name)
        if dtype is np.bool_:
            frame[name] = frame[name] > 0.5
        elif dtype is np.int64 and name != "step":
            frame[name] = np.rint(frame[name]).astype(np.int64)
    return frame.sort_values("step", kind="stable", ignore_index=True)


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


#: Tables of the topics that are not labelled arrays: message type -> (bag time ns, message) -> row.
_ROWS: dict[str, Callable[[int, Any], dict[str, Any]]] = {
    "rosgraph_msgs/msg/Clock": lambda _stamp, m: {"clock_ns": _ns(m.clock)},
    "std_msgs/msg/String": lambda stamp, m: {"bag_time_ns": stamp, "reason": str(m.data)},
    "rcl_interfaces/msg/Log": lambda stamp, m: {
        "bag_time_ns": stamp, "stamp_ns": _ns(m.stamp), "level": int(m.level), "name": str(m.name),
        "msg": str(m.msg), "file": str(m.file), "function": str(m.function), "line": int(m.line)},
}


def read_run(path: str | Path) -> dict[str, pd.DataFrame]:
    """Read every recorded topic of a run into a table.

    Parameters
    ----------
    path : str or Path
        A run directory holding ``bag/``, a bag directory, or its ``.mcap`` / ``.db3`` file.

    Returns
    -------
    dict of str to pandas.DataFrame
        Topic name as in the bag (``/inverter/measurement``, ``/inv1/clock``) -> its table (columns in the module
        docstring), one row per message; only topics with messages.

    Raises
    ------
    BagFormatError
        If the path is not a readable bag, or a labelled topic changes its labels or sizes.

    Warns
    -----
    IncompleteRunWarning
        If the bag holds fewer messages than its metadata lists, or fewer steps than its ``run.json`` says.
    """
    bag = resolve_bag_path(path)
    recorded = read_topics(bag, lambda types: {t for t, msgtype in types.items()
                                               if msgtype == ARRAY_TYPE or msgtype in _ROWS})
    _warn_if_short(bag, _listed_counts(bag), {topic: len(messages.log_time_ns) for topic, messages in recorded.items()})
    tables = {}
    for topic, messages in recorded.items():
        if not len(messages.log_time_ns):
            continue
        if messages.msgtype == ARRAY_TYPE:
            tables[topic] = _labelled(topic, messages, bag)
        else:
            row = _ROWS[messages.msgtype]
            tables[topic] = pd.DataFrame([row(int(stamp), msg) for stamp, msg in
                                          zip(messages.log_time_ns.tolist(), messages.messages or [], strict=True)])
    return dict(sorted(tables.items()))


def _listed_counts(bag: Path) -> dict[str, int]:
    """Each topic's message count as the bag's ``metadata.yaml`` lists it (empty if it has none or cannot be read)."""
    try:
        metadata = yaml.safe_load((bag / "metadata.yaml").read_text())
        entries = metadata["rosbag2_bagfile_information"]["topics_with_message_count"]
        return {str(e["topic_metadata"]["name"]): int(e["message_count"]) for e in entries}
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        return {}


def _warn_if_short(bag: Path, listed: dict[str, int], held: dict[str, int]) -> None:
    """Warn when the bag holds fewer messages than its metadata lists, or fewer steps than its ``run.json`` says."""
    short = {topic: (held.get(topic, 0), count) for topic, count in listed.items() if held.get(topic, 0) < count}
    if short:
        warnings.warn(f"{bag} holds fewer messages than its metadata.yaml lists: " + ", ".join(
            f"{topic} {has} of {count}" for topic, (has, count) in short.items()), IncompleteRunWarning, stacklevel=3)
    record = bag.parent / "run.json"
    try:
        steps = int(json.loads(record.read_text())["steps"])
    except (OSError, ValueError, KeyError, TypeError):
        return  # no run record (a bag on its own)
    measured = max((count for topic, count in held.items() if topic.endswith("/" + schema.MEASUREMENT_TOPIC)),
                   default=0)
    if measured < steps:
        warnings.warn(f"{bag} holds {measured} measurements but {record} says the run had {steps} steps; the bag "
                      "is incomplete", IncompleteRunWarning, stacklevel=3)


def table_file_name(topic: str, fmt: str) -> str:
    """Return the file of a topic's table: ``/inv1/inverter/measurement`` -> ``inv1_inverter_measurement.<fmt>``."""
    return re.sub(r"[^A-Za-z0-9_]+", "_", topic.strip("/")) + "." + fmt


def export_run(path: str | Path, out_dir: str | Path, fmt: Literal["parquet", "csv"] = "parquet",
               force: bool = False) -> list[Path]:
    """Write one table file per topic of a run (:func:`read_run`) into ``out_dir``; return the files.

    Parquet (pyarrow) keeps the dtypes; CSV has a header line of column names and no index column. ``out_dir`` is
    claimed for the export (:func:`gfvsi_common.outdir.claim_output_dir`): new or empty, unless ``force``.

    Raises
    ------
    BagFormatError
        As :func:`read_run`.
    OutputDirError
        ``out_dir`` is a file, another tool's while it runs, holds files (without ``force``) or cannot be written.
    ValueError
        If ``fmt`` is not one of :data:`FORMATS`.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r} is not one of {', '.join(FORMATS)}")
    with claim_output_dir(out_dir, "bag_export", force=force) as claim:
        tables = read_run(path)
        files = []
        names = [table_file_name(topic, fmt) for topic in tables]
        if len(set(names)) != len(names):
            raise BagFormatError(f"{path}: two topics map to one file name ({', '.join(names)})")
        for (_topic, frame), name in zip(tables.items(), names, strict=True):
            file = claim.path / name
            if fmt == "parquet":
                frame.to_parquet(file, engine="pyarrow", index=False)
            else:
                frame.to_csv(file, index=False)
            files.append(file)
    return files


def main(argv: list[str] | None = None) -> int:
    """Run ``bag_export``: exit 0 with the files written, 1 for a bag that cannot be read, 2 for bad usage."""
    parser = argparse.ArgumentParser(
        prog="bag_export",
        description="Write one table per recorded topic of a gfvsi run (columns = the field labels, SI units; one "
        "row per message, in step order) as Parquet or CSV.",
    )
    parser.add_argument("run", type=Path, help="run directory (holding bag/), bag directory or .mcap file")
    parser.add_argument("--out", required=True, help="directory for the tables (new or empty; created if missing)")
    parser.add_argument("--format", choices=FORMATS, default="parquet", help="file format (default: parquet)")
    parser.add_argument("--force", action="store_true", help="write into --out although it holds files")
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", IncompleteRunWarning)
            files = export_run(args.run, args.out, args.format, force=args.force)
        for warning in caught:
            print(f"bag_export: warning: {warning.message}", file=sys.stderr)
    except OutputDirError as error:
        print(f"bag_export: {error}", file=sys.stderr)
        return 2
    except BagFormatError as error:
        print(f"bag_export: {error}", file=sys.stderr)
        return 1
    for file in files:
        print(file)
    return 0


if __name__ == "__main__":
    sys.exit(main())
