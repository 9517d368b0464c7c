"""Read the messages of an MCAP bag a chunk at a time, the per-step arrays decoded with numpy.

A rosbags ``deserialize`` costs ~100 us a message in Python; a 0.3 s run holds 48 000 of them. The per-step topics
are ``std_msgs/Float64MultiArray`` of one fixed CDR layout each (:mod:`gfvsi_interfaces.cdr`), so this module takes
each chunk's raw records from the file (the ``mcap`` reader's summary gives the chunks and their message indexes,
which give every message's offset in its chunk), checks the layout's identifying bytes of all of a topic's messages
at once, and views their values as one float64 matrix (``np.frombuffer`` at the layout's offsets). A topic whose
messages do not all share one such layout, and every other topic, is handed back as raw CDR messages for rosbags to
deserialise. :func:`read_mcap` returns None for a bag it does not read this way (not MCAP, compressed files, no
summary or message indexes); the caller then reads it with rosbags.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

import numpy as np
import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Chunk

from gfvsi_interfaces.cdr import CDR_LE, array_layout

__all__ = ["ARRAY_TYPE", "Topic", "read_mcap"]

ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
_MESSAGE = 0x05  # opcodes of the MCAP records read here
_MESSAGE_INDEX = 0x07
_CHUNK = 0x06
_MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel id, sequence, log time, publish time
_INDEX_ENTRY = np.dtype([("log_time", "<u8"), ("offset", "<u8")])
_YAML = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: the pure-Python loader takes 50 ms on metadata.yaml


@dataclass
class Topic:
    """The messages of one topic, in log-time order (ties in file order).

    Attributes
    ----------
    name, msgtype : str
        Topic name and ROS message type (``std_msgs/msg/Float64MultiArray``).
    log_time_ns : ndarray of int64
        Bag time of each message, ns.
    label : str or None
        The label of a labelled array topic read in place, else None.
    values : ndarray or None
        Shape (n_messages, n_fields): the values of each message, when read in place.
    raw : list of bytes or None
        The CDR bytes of each message, when not read in place.
    """

    name: str
    msgtype: str
    log_time_ns: np.ndarray
    label: str | None = None
    values: np.ndarray | None = None
    raw: list[bytes] | None = None

    def __len__(self) -> int:
        """Return the number of messages."""
        return int(self.log_time_ns.size)


def _mcap_files(bag: Path) -> list[Path] | None:
    """Return the bag's storage files, in order, if they are all uncompressed MCAP; else None."""
    try:
        info = yaml.load((bag / "metadata.yaml").read_text(), Loader=_YAML)["rosbag2_bagfile_information"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None
    files = [bag / name for name in info.get("relative_file_paths") or []]
    if (info.get("storage_identifier") != "mcap" or info.get("compression_mode") or not files
            or any(f.suffix != ".mcap" or not f.is_file() for f in files)):
        return None
    return files


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "zstd":
        import zstandard

        return zstandard.decompress(chunk.data, chunk.uncompressed_size)
    if chunk.compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(chunk.data))
    if chunk.compression:
        raise McapError(f"unknown chunk compression {chunk.compression!r}")
    return chunk.data


def _message_index(data: bytes, at: int) -> np.ndarray:
    """Return the (log time, offset in the chunk) entries of the MessageIndex record at byte ``at`` of the file."""
    if data[at] != _MESSAGE_INDEX:
        raise McapError(f"no message index at byte {at}")
    (size,) = struct.unpack_from("<I", data, at + 1 + 8 + 2)
    return np.frombuffer(data, _INDEX_ENTRY, size // _INDEX_ENTRY.itemsize, at + 1 + 8 + 2 + 4)


def _read_file(path: Path, wanted: set[str] | None) -> dict[str, tuple[str, list[bytes], list[np.ndarray]]] | None:
    """Return per topic of ``path`` its type, each chunk's records and its messages' index entries; None: unindexed."""
    with path.open("rb") as stream:
        summary = SeekingReader(stream).get_summary()
    if summary is None or summary.statistics is None:
        return None
    data = path.read_bytes()
    counts = summary.statistics.channel_message_counts
    topics: dict[str, tuple[str, list[bytes], list[np.ndarray]]] = {}
    by_channel: dict[int, tuple[str, list[bytes], list[np.ndarray]]] = {}
    for channel_id, channel in summary.channels.items():
        if wanted is not None and channel.topic not in wanted:
            continue
        schema = summary.schemas.get(channel.schema_id)
        if channel.message_encoding != "cdr" or schema is None:
            return None
        entry = topics.setdefault(channel.topic, (schema.name, [], []))
        if entry[0] != schema.name:
            return None
        by_channel[channel_id] = entry
    indexed = {channel_id: 0 for channel_id in by_channel}
    for chunk_index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        offsets = {c: at for c, at in chunk_index.message_index_offsets.items() if c in by_channel}
        if not offsets:
            continue
        head = chunk_index.chunk_start_offset
        if data[head] != _CHUNK:
            raise McapError(f"no chunk at byte {head}")
        chunk = Chunk.read(ReadDataStream(BytesIO(data[head + 9: head + 9 + chunk_index.chunk_length])))
        records = _decompress(chunk)
        for channel_id, at in offsets.items():
            entries = _message_index(data, at)
            if entries.size:
                _, chunks, indexes = by_channel[channel_id]
                chunks.append(records)
                indexes.append(entries)
                indexed[channel_id] += entries.size
    if any(indexed[c] != counts.get(c, 0) for c in by_channel):
        return None  # a chunk without message indexes: read the records in order with rosbags instead
    return topics


def _in_place(records: bytes, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return where the CDR data of the messages at ``offsets`` of a chunk start, and their lengths."""
    length = _rows(records, offsets + 1, 8).view("<u8")[:, 0]
    return offsets + _MESSAGE_HEAD, length.astype(np.int64) - (_MESSAGE_HEAD - 9)


def _rows(records: bytes, starts: np.ndarray, size: int) -> np.ndarray:
    """Return the ``size`` bytes from each of ``starts``, shape (len(starts), size), copied a row at a time."""
    buffer = np.frombuffer(records, np.uint8)
    windows = np.lib.stride_tricks.as_strided(buffer, (buffer.size - size + 1, size), (1, 1), writeable=False)
    rows: np.ndarray = windows[starts]
    return rows


def _decode(name: str, msgtype: str, chunks: list[bytes], indexes: list[np.ndarray]) -> Topic:
    """Return one topic's messages: the labelled arrays of one layout read in place, any other kept raw."""
    times = np.concatenate([e["log_time"] for e in indexes]).astype(np.int64)
    order = np.lexsort((np.concatenate([e["offset"] for e in indexes]),
                        np.repeat(np.arange(len(indexes)), [e.size for e in indexes]), times))
    spans = [_in_place(records, e["offset"].astype(np.int64)) for records, e in zip(chunks, indexes, strict=True)]
    if msgtype == ARRAY_TYPE:
        values = _arrays(chunks, spans)
        if values is not None:
            label, matrix = values
            return Topic(name, msgtype, times[order], label=label, values=matrix[order])
    raw = [records[s:s + n] for records, (start, length) in zip(chunks, spans, strict=True)
           for s, n in zip(start.tolist(), length.tolist(), strict=True)]
    return Topic(name, msgtype, times[order], raw=[raw[i] for i in order.tolist()])


def _first_label(cdr: bytes) -> tuple[str, int] | None:
    """Return the label and value count of a one-dimension ``Float64MultiArray`` message (None: not one)."""
    if len(cdr) < 16 or cdr[:4] != CDR_LE or struct.unpack_from("<I", cdr, 4)[0] != 1:
        return None
    (size,) = struct.unpack_from("<I", cdr, 8)
    if size < 1 or 12 + size > len(cdr) or cdr[12 + size - 1] != 0:
        return None
    try:
        label = cdr[12:12 + size - 1].decode()
    except UnicodeDecodeError:
        return None
    n_values = (len(cdr) - array_layout(label, 0).size) // 8
    return (label, n_values) if n_values >= 0 else None


def _arrays(chunks: list[bytes], spans: list[tuple[np.ndarray, np.ndarray]]) -> tuple[str, np.ndarray] | None:
    """Return the label and values of every message when all have the layout of the first (file order); else None."""
    start, length = spans[0][0][0], spans[0][1][0]
    first = _first_label(chunks[0][start:start + length])
    if first is None:
        return None
    layout = array_layout(*first)
    blocks = []
    for records, (start, length) in zip(chunks, spans, strict=True):
        if np.any(length != layout.size):
            return None
        messages = _rows(records, start, layout.size)
        for at, part in layout.signature:
            if not np.all(messages[:, at:at + len(part)] == np.frombuffer(part, np.uint8)):
                return None
        blocks.append(messages[:, layout.values_at:])
    values = np.ascontiguousarray(np.concatenate(blocks)).view("<f8")
    return layout.label, values


def read_mcap(bag: Path, topics: set[str] | None = None) -> dict[str, Topic] | None:
    """Read the topics ``topics`` (all when None) of a bag directory of uncompressed MCAP files.

    Returns
    -------
    dict of str to Topic or None
        Topic name -> its messages, for every recorded topic asked for (empty ones included); None when the bag is
        not one this reader takes (then read it with rosbags).

    Raises
    ------
    mcap.exceptions.McapError
        If a file is not valid MCAP.
    """
    files = _mcap_files(bag)
    if files is None:
        return None
    merged: dict[str, tuple[str, list[bytes], list[np.ndarray]]] = {}
    for path in files:
        read = _read_file(path, topics)
        if read is None:
            return None
        for name, (msgtype, chunks, indexes) in read.items():
            entry = merged.setdefault(name, (msgtype, [], []))
            if entry[0] != msgtype:
                return None
            entry[1].extend(chunks)
            entry[2].extend(indexes)
    return {name: _decode(name, msgtype, chunks, indexes) if indexes else
            Topic(name, msgtype, np.zeros(0, np.int64), raw=[]) for name, (msgtype, chunks, indexes) in merged.items()}
