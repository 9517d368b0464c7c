"""``recover_bag``: rebuild a readable rosbag2 bag from the MCAP file of a recorder that died.

A SIGKILLed recorder leaves ``<bag>/<bag>.mcap`` without summary and footer and no ``metadata.yaml``, so readers
refuse the bag. The file's records are read in order with the ``mcap`` library's stream reader until the first
incomplete one (a chunk cut short by the kill); every schema, channel and message of the complete chunks is written
into a new bag with rosbags' writer (message types from the Jazzy type store, the channels' offered QoS, the
original log times), in a fresh temporary folder beside the bag (``.<bag>.recovering-*``, created for this recovery
alone and removed after it; nothing else of that name is touched). The damaged directory is kept beside it as
``<bag>.damaged``, so nothing is lost. A bag that a live process still has open (a recorder writing it) is refused:
it is not damaged, only unfinished, and moving it would take it from under its writer.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import struct
import sys
import tempfile
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_typestore

__all__ = ["RecoveryError", "RecoveryResult", "main", "recover_bag", "sealed_counts"]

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


def sealed_counts(bag: str | Path) -> tuple[Counter[str], Counter[str]]:
    """Return the messages per topic that a closed bag's MCAP file holds, and those its ``metadata.yaml`` lists.

    The first come from the MCAP summary the writer sealed at close (the messages in the file), the second from
    what rosbags wrote beside it; a bag changed under its writer shows the two differ.

    Raises
    ------
    RecoveryError
        If ``bag`` has no single ``.mcap`` file, the file has no summary (not closed: see :func:`recover_bag`), or
        ``metadata.yaml`` is missing or unreadable.
    """
    bag = Path(bag)
    source = _mcap_file(bag)
    try:
        with source.open("rb") as stream:
            summary = make_reader(stream).get_summary()
    except (McapError, EOFError, struct.error, OSError) as error:
        raise RecoveryError(f"{source}: not a closed MCAP file ({error}); recover_bag {bag} rebuilds it") from None
    if summary is None or summary.statistics is None:
        raise RecoveryError(f"{source} has no summary (its writer did not close it); recover_bag {bag} rebuilds it")
    sealed = Counter({summary.channels[channel].topic: count
                      for channel, count in summary.statistics.channel_message_counts.items()})
    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        listed = Counter({entry["topic_metadata"]["name"]: int(entry["message_count"])
                          for entry in info["topics_with_message_count"]})
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise RecoveryError(f"{bag}/metadata.yaml is missing or unreadable ({error})") from None
    return +sealed, +listed


def _writers(file: Path) -> list[int]:
    """Return the pids of the live processes that have ``file`` open (``/proc/<pid>/fd``)."""
    target = os.path.realpath(file)
    pids = []
    for process in Path("/proc").glob("[0-9]*"):
        with contextlib.suppress(OSError):
            if any(os.readlink(fd) == target for fd in (process / "fd").iterdir()):
                pids.append(int(process.name))
    return pids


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
        If ``bag`` is not a directory with one ``.mcap`` file, holds no complete chunk, is open in a live process
        (a recorder still writing it), or ``<bag>.damaged`` exists.
    """
    bag = Path(bag)
    source = _mcap_file(bag)
    if (bag / "metadata.yaml").is_file() and _readable(bag):
        with AnyReader([bag]) as reader:
            counts = Counter({c.topic: c.msgcount for c in reader.connections})
        return RecoveryResult(bag, None, counts)
    if writers := [pid for pid in _writers(source) if pid != os.getpid()]:
        raise RecoveryError(f"{source} is open in process {', '.join(map(str, writers))} (a recorder still writing "
                            "it?); recover it once that process has ended")
    damaged = bag.with_name(bag.name + ".damaged")
    if damaged.exists():
        raise RecoveryError(f"{damaged} exists already (an earlier recovery?); move it away and retry")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{bag.name}.recovering-", dir=bag.parent))
    except OSError as error:
        raise RecoveryError(f"cannot create a folder beside {bag} to rebuild it in: {error.strerror}") from None
    try:
        counts = _rewrite(source, staging / bag.name)
        if not counts:
            raise RecoveryError(f"{source}: no complete chunk to recover (the recorder died before sealing one)")
        bag.rename(damaged)
        (staging / bag.name).rename(bag)
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # our own fresh folder: what is left of the rebuilt copy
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
