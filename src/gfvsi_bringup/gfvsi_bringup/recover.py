"""``recover_bag``: rebuild a readable rosbag2 bag from the MCAP file of a recorder that died.

A SIGKILLed recorder leaves ``<bag>/<bag>.mcap`` without summary and footer and no ``metadata.yaml``, so readers
refuse the bag. The file's records are read in order with the ``mcap`` library's stream reader until the first
incomplete one (a chunk cut short by the kill); every schema, channel and message of the complete chunks is written
into a new bag with rosbags' writer (message types from the Jazzy type store, the channels' offered QoS, the
original log times). The damaged directory is kept beside it as ``<bag>.damaged``, so nothing is lost.
"""

from __future__ import annotations

import argparse
import shutil
import struct
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_typestore

__all__ = ["RecoveryError", "RecoveryResult", "main", "recover_bag"]

BAG_VERSION: Literal[9] = 9  # rosbag2 metadata version of Jazzy, as the recorder writes


class RecoveryError(ValueError):
    """The path is not a recoverable bag; the message says why and what to do."""


@dataclass
class RecoveryResult:
    """What :func:`recover_bag` did.

    Attributes
    ----------
    bag : Path
        The readable bag (the original path).
    damaged : Path or None
        Where the original directory was moved; None if the bag was readable already.
    counts : Counter
        Messages per topic in the recovered bag.
    """

    bag: Path
    damaged: Path | None
    counts: Counter[str] = field(default_factory=Counter)


def _readable(bag: Path) -> bool:
    try:
        with AnyReader([bag]):
            return True
    except (AnyReaderError, FileNotFoundError, ValueError):
        return False


def _mcap_file(bag: Path) -> Path:
    if not bag.is_dir():
        raise RecoveryError(f"{bag}: not a bag directory")
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise RecoveryError(f"{bag}: expected one .mcap file, found {len(files)}; recover_bag reads MCAP bags")
    return files[0]


def _rewrite(source: Path, target: Path) -> Counter[str]:
    """Copy every complete record of ``source`` (an MCAP file) into a new bag at ``target``."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    schemas: dict[int, Schema] = {}
    connections: dict[int, Connection] = {}
    counts: Counter[str] = Counter()
    writer = Writer(target, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    with source.open("rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in connections:
                    msgtype = schemas[record.schema_id].name
                    if msgtype not in typestore.fielddefs:
                        raise RecoveryError(f"{source}: topic {record.topic} has type {msgtype}, which the Jazzy "
                                            "type store does not know")
                    qos = parse_qos(record.metadata.get("offered_qos_profiles", "[]"))
                    connections[record.id] = writer.add_connection(
                        record.topic, msgtype, typestore=typestore, offered_qos_profiles=qos
                    )
                elif isinstance(record, Message) and record.channel_id in connections:
                    writer.write(connections[record.channel_id], record.log_time, record.data)
                    counts[connections[record.channel_id].topic] += 1
        except (McapError, EOFError, struct.error):
            pass  # the first incomplete record: what the kill cut short
    writer.close()
    return counts


def recover_bag(bag: str | Path) -> RecoveryResult:
    """Make ``bag`` readable again from the complete chunks of its MCAP file.

    Parameters
    ----------
    bag : str or Path
        A bag directory written by the gfvsi recorder (or any MCAP rosbag2 bag of Jazzy message types).

    Returns
    -------
    RecoveryResult
        ``damaged`` is None when the bag was readable already (nothing is changed then).

    Raises
    ------
    RecoveryError
        If ``bag`` is not a directory with one ``.mcap`` file, holds no complete chunk, or ``<bag>.damaged`` exists.
    """
    bag = Path(bag)
    source = _mcap_file(bag)
    if (bag / "metadata.yaml").is_file() and _readable(bag):
        with AnyReader([bag]) as reader:
            counts = Counter({c.topic: c.msgcount for c in reader.connections})
        return RecoveryResult(bag, None, counts)
    damaged = bag.with_name(bag.name + ".damaged")
    if damaged.exists():
        raise RecoveryError(f"{damaged} exists already (an earlier recovery?); move it away and retry")
    staging = bag.parent / f".{bag.name}.recovering"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        counts = _rewrite(source, staging / bag.name)
        if not counts:
            raise RecoveryError(f"{source}: no complete chunk to recover (the recorder died before sealing one)")
        bag.rename(damaged)
        (staging / bag.name).rename(bag)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return RecoveryResult(bag, damaged, counts)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``recover_bag BAG``; exit 0 recovered or readable, 2 not recoverable."""
    parser = argparse.ArgumentParser(
        prog="recover_bag", description=__doc__.split("\n\n")[0].split(": ", 1)[1],
        epilog="The damaged directory is kept as BAG.damaged. Exit status: 0 recovered (or readable already), "
        "2 not a recoverable bag.",
    )
    parser.add_argument("bag", type=Path, help="bag directory (holding one .mcap file)")
    args = parser.parse_args(argv)
    try:
        result = recover_bag(args.bag)
    except RecoveryError as error:
        print(f"recover_bag: {error}", file=sys.stderr)
        return 2
    summary = ", ".join(f"{topic} {count}" for topic, count in sorted(result.counts.items()))
    if result.damaged is None:
        print(f"recover_bag: {result.bag} is readable already ({summary})")
    else:
        print(f"recover_bag: {result.bag} rebuilt from its complete chunks ({summary}); the original is in "
              f"{result.damaged}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
