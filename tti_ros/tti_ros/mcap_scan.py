"""Read an MCAP file record by record and say exactly what in it can be trusted.

The scan never trusts a length, an offset or a summary it has not checked: each record must fit
in the file, each chunk must decompress to its stated size and match its CRC (where it has one),
the data section must match DataEnd's CRC and the summary the Footer's; the summary's channels
and statistics must agree with what the data section holds. Whatever fails is one line in
`problems`; a chunk that fails is not read at all (its messages are counted as lost, from its
message indexes where they are readable). A file cut short (a recorder killed) is scanned up
to the cut; the complete records of a torn chunk can be read with `torn_prefix` (zstd, lz4 and
uncompressed chunks decompress up to the cut).

Messages are not held: `iter_messages` reads the good chunks again (and checks them again) in
log-time order, so a large bag is replayed chunk by chunk.
"""
from __future__ import annotations

import heapq
import io
import mmap
import struct
import zlib
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Message, MessageIndex, Metadata,
                          Schema, Statistics)

from tti_ros.mcap_writer import MAGIC

#: What parsing a damaged record can raise (truncated fields, bad UTF-8, impossible sizes).
PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError, IndexError, OverflowError,
                MemoryError, zstandard.ZstdError, RuntimeError)
_FOOTER_BYTES = 9 + 20 + len(MAGIC)


@dataclass
class ChunkScan:
    """One chunk: where it is, whether its contents can be trusted, what it holds or lost."""

    offset: int
    length: int  # of the record's content, as the scan found it
    start_ns: int
    end_ns: int
    verified: bool  # its CRC matched (False: it has none)
    counts: dict[int, int] = field(default_factory=dict)  # channel id -> messages (good chunks)
    damage: str = ""  # why it cannot be read ("" for a good chunk)
    lost: dict[int, int] = field(default_factory=dict)  # channel id -> messages (damaged chunks, by index)


@dataclass
class McapScan:
    path: Path
    size: int
    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[ChunkScan] = field(default_factory=list)
    loose: list[Message] = field(default_factory=list)  # messages outside chunks (unchunked writers)
    rosbag2_metadata: str | None = None
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    torn_at: int | None = None  # offset of the record the file is cut in (or whose length is damaged)
    resumed_from_summary: bool = False  # the chunks after torn_at were found through the summary
    complete: bool = False  # Footer and trailing magic present
    statistics: Statistics | None = None
    data_crc_checked: bool = False
    summary_crc_checked: bool = False

    @property
    def good_chunks(self) -> list[ChunkScan]:
        return [c for c in self.chunks if not c.damage]

    def counts(self) -> dict[int, int]:
        """Channel id -> messages that can be read."""
        out: dict[int, int] = defaultdict(int)
        for chunk in self.good_chunks:
            for cid, n in chunk.counts.items():
                out[cid] += n
        for msg in self.loose:
            out[msg.channel_id] += 1
        return dict(out)

    def lost(self) -> dict[int, int]:
        out: dict[int, int] = defaultdict(int)
        for chunk in self.chunks:
            for cid, n in chunk.lost.items():
                out[cid] += n
        return dict(out)

    def unverified_chunks(self) -> int:
        return sum(1 for c in self.good_chunks if not c.verified)


_MESSAGE_HEAD = struct.Struct("<HIQQ")


def _parse(record_class, content: bytes):
    if record_class is Message:  # the hot path: a struct, not the generic stream reader
        channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(content)
        return Message(channel_id=channel_id, sequence=sequence, log_time=log_time, publish_time=publish_time,
                       data=bytes(content[_MESSAGE_HEAD.size:]))
    return record_class.read(ReadDataStream(io.BytesIO(content)))


def _decompress(chunk: Chunk, allow_prefix: bool = False) -> bytes:
    if chunk.compression == "":
        return chunk.data
    if chunk.compression == "zstd":
        if allow_prefix:
            return zstandard.ZstdDecompressor().decompressobj().decompress(chunk.data)
        return zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    if chunk.compression == "lz4":
        if allow_prefix:
            return lz4.frame.LZ4FrameDecompressor().decompress(chunk.data)
        return lz4.frame.decompress(chunk.data)
    raise ValueError(f"compression {chunk.compression!r} is not one MCAP defines")


def _records(buf, start: int, end: int):
    """(offset, opcode, content) of each complete record in buf[start:end]; stops at a cut."""
    pos = start
    while pos + 9 <= end:
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        if pos + 9 + length > end:
            return
        yield pos, opcode, memoryview(buf)[pos + 9:pos + 9 + length]
        pos += 9 + length


def chunk_messages(chunk: Chunk, allow_prefix: bool = False) -> list[Message]:
    """The messages in a chunk's records (raises a PARSE_ERRORS error if it does not decode)."""
    return [r for r in chunk_records(chunk, allow_prefix) if isinstance(r, Message)]


def chunk_records(chunk: Chunk, allow_prefix: bool = False) -> list:
    """The Schema, Channel and Message records in a chunk (some writers define channels there)."""
    records = _decompress(chunk, allow_prefix)
    if not allow_prefix:
        if len(records) != chunk.uncompressed_size:
            raise ValueError(f"decompresses to {len(records)} bytes, not {chunk.uncompressed_size}")
        if chunk.uncompressed_crc and zlib.crc32(records) != chunk.uncompressed_crc:
            raise ValueError("CRC mismatch")
    kinds = {Opcode.MESSAGE: Message, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel}
    return [_parse(kinds[opcode], content) for _pos, opcode, content in _records(records, 0, len(records))
            if opcode in kinds]


def _message_index_counts(buf, pos: int, end: int) -> dict[int, int]:
    """Channel -> messages from the MessageIndex records following a chunk."""
    counts = {}
    for _pos, opcode, content in _records(buf, pos, end):
        if opcode != Opcode.MESSAGE_INDEX:
            break
        try:
            index = _parse(MessageIndex, content)
        except PARSE_ERRORS:
            break
        counts[index.channel_id] = counts.get(index.channel_id, 0) + len(index.records)
    return counts


def scan(path: str | Path) -> McapScan:
    """Scan an MCAP file (see the module docstring). Raises OSError only for an unreadable file."""
    path = Path(path)
    with open(path, "rb") as f:
        size = f.seek(0, io.SEEK_END)
        result = McapScan(path=path, size=size)
        if size < len(MAGIC) or _read(f, 0, len(MAGIC)) != MAGIC:
            result.problems.append(f"{path.name}: not an MCAP file (no MCAP magic at the start)")
            return result
        buf = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            _scan_data(buf, result)
            if result.complete:
                _scan_summary(buf, result)
            elif result.torn_at is not None and _has_footer(buf, size):
                _resume_from_summary(buf, result)
        finally:
            buf.close()
    return result


def _read(f, offset: int, n: int) -> bytes:
    f.seek(offset)
    return f.read(n)


def _scan_data(buf, result: McapScan) -> None:
    name = result.path.name
    pos, end = len(MAGIC), result.size
    data_end_at = None
    while pos < end:
        if pos + 9 > end:
            result.torn_at = pos
            break
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        if pos + 9 + length > end:
            result.torn_at = pos
            break
        content = buf[pos + 9:pos + 9 + length]
        if opcode == Opcode.DATA_END:
            data_end_at = pos
            try:
                crc = _parse(DataEnd, content).data_section_crc
            except PARSE_ERRORS:
                crc = None
                result.problems.append(f"{name}: the DataEnd record at byte {pos} is damaged")
            if crc:
                result.data_crc_checked = True
                if _crc(buf, 0, pos) != crc:
                    result.problems.append(f"{name}: data section CRC mismatch (a byte between the header and "
                                           "the summary differs from what was written)")
            break
        next_pos = pos + 9 + length
        try:
            next_pos = _data_record(buf, result, pos, opcode, content)
        except PARSE_ERRORS as err:
            result.problems.append(f"{name}: damaged {_opname(opcode)} record at byte {pos} ({_why(err)})")
        pos = next_pos
    if result.torn_at is not None:
        result.problems.append(f"{name}: the record at byte {result.torn_at} runs past the end of the file "
                               f"({result.size} bytes): the file is cut short (was the recorder killed? bag_recover "
                               "rescues what it holds) or that record's length is damaged")
        return
    if data_end_at is None:
        result.problems.append(f"{name}: no DataEnd record: the file ends without its summary")
        return
    if end - data_end_at < _FOOTER_BYTES or not _has_footer(buf, end):
        result.problems.append(f"{name}: no Footer and closing magic at the end of the file")
        return
    result.complete = True


def _crc(buf, start: int, end: int, step: int = 1 << 24) -> int:
    """CRC32 of buf[start:end], read in pieces (a bag may be larger than the memory to spare)."""
    crc = 0
    for at in range(start, end, step):
        crc = zlib.crc32(buf[at:min(at + step, end)], crc)
    return crc


def _has_footer(buf, end: int) -> bool:
    tail = buf[end - _FOOTER_BYTES:end] if end >= len(MAGIC) + _FOOTER_BYTES else b""
    return tail[-len(MAGIC):] == MAGIC and tail[:1] == bytes([Opcode.FOOTER])


def _checked_summary(buf, result: McapScan):
    """(start, end) of the summary section if the Footer is readable and points inside the file,
    and the summary CRC, where there is one, matches; else None (and a problem or note)."""
    name, end = result.path.name, result.size
    try:
        footer = _parse(Footer, bytes(buf[end - _FOOTER_BYTES + 9:end - len(MAGIC)]))
    except PARSE_ERRORS:
        result.problems.append(f"{name}: the Footer is damaged")
        return None
    footer_at = end - _FOOTER_BYTES
    if footer.summary_start == 0:
        result.notes.append(f"{name}: no summary section")
        return None
    if not 0 < footer.summary_start <= footer_at:
        result.problems.append(f"{name}: the Footer points outside the file (summary at byte {footer.summary_start})")
        return None
    if footer.summary_crc:
        result.summary_crc_checked = True
        expected = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, footer.summary_start, footer.summary_offset_start),
                              _crc(buf, footer.summary_start, footer_at))
        if expected != footer.summary_crc:
            result.problems.append(f"{name}: summary CRC mismatch (the summary section differs from what was written)")
            return None
    return footer.summary_start, footer_at


def _resume_from_summary(buf, result: McapScan) -> None:
    """A record's length is damaged mid-file (the file still ends in its Footer): read the chunks
    after it where the summary's chunk indexes say they are, if the summary passes its CRC."""
    bounds = _checked_summary(buf, result)
    if bounds is None or not result.summary_crc_checked:
        return
    resumed = 0
    for _pos, opcode, content in _records(buf, *bounds):
        try:
            if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                record = _parse(Schema if opcode == Opcode.SCHEMA else Channel, content)
                table = result.schemas if opcode == Opcode.SCHEMA else result.channels
                table.setdefault(record.id, record)
            elif opcode == Opcode.CHUNK_INDEX:
                index = _parse(ChunkIndex, content)
                at = index.chunk_start_offset
                if at >= result.torn_at and at + 9 <= bounds[0] and buf[at] == Opcode.CHUNK:
                    # the damaged record itself: its length from the index (its CRC still decides)
                    length = index.chunk_length - 9 if at == result.torn_at else struct.unpack_from("<Q", buf, at + 1)[0]
                    if at + 9 + length <= bounds[0]:
                        _data_chunk(buf, result, at, buf[at + 9:at + 9 + length])
                        resumed += 1
        except PARSE_ERRORS:
            continue
    result.resumed_from_summary = resumed > 0
    if resumed:
        result.notes.append(f"{result.path.name}: {resumed} chunks after the damaged record read where the summary "
                            "indexes them")


def _data_record(buf, result: McapScan, pos: int, opcode: int, content: bytes) -> int:
    """Take one data-section record; return where the next record starts."""
    name = result.path.name
    nxt = pos + 9 + len(content)
    if opcode == Opcode.HEADER:
        header = _parse(Header, content)
        result.profile, result.library = header.profile, header.library
    elif opcode == Opcode.SCHEMA:
        schema = _parse(Schema, content)
        _define(result.schemas, schema, result, f"{name}: schema {schema.id}")
    elif opcode == Opcode.CHANNEL:
        channel = _parse(Channel, content)
        _define(result.channels, channel, result, f"{name}: channel {channel.id} ({channel.topic})")
    elif opcode == Opcode.MESSAGE:
        result.loose.append(_parse(Message, content))
    elif opcode == Opcode.CHUNK:
        nxt = _data_chunk(buf, result, pos, content)
    elif opcode == Opcode.METADATA:
        meta = _parse(Metadata, content)
        if meta.name == "rosbag2":
            result.rosbag2_metadata = meta.metadata.get("serialized_metadata")
    return nxt


def _define(table: dict, record, result: McapScan, what: str) -> None:
    if record.id in table and table[record.id] != record:
        result.problems.append(f"{what} is defined twice, differently")
    table[record.id] = record


def _data_chunk(buf, result: McapScan, pos: int, content: bytes) -> int:
    chunk = _parse(Chunk, content)
    nxt = pos + 9 + len(content)
    index_counts = _message_index_counts(buf, nxt, result.size)
    scan_ = ChunkScan(offset=pos, length=len(content), start_ns=chunk.message_start_time, end_ns=chunk.message_end_time,
                      verified=bool(chunk.uncompressed_crc))
    try:
        records = chunk_records(chunk)
        for record in records:
            if isinstance(record, Schema):
                _define(result.schemas, record, result, f"{result.path.name}: schema {record.id}")
            elif isinstance(record, Channel):
                _define(result.channels, record, result, f"{result.path.name}: channel {record.id} ({record.topic})")
        scan_.counts = _count(r for r in records if isinstance(r, Message))
        if index_counts and index_counts != scan_.counts:
            result.notes.append(f"{result.path.name}: the message index after the chunk at byte {pos} "
                                "disagrees with the chunk")
    except PARSE_ERRORS as err:
        scan_.damage = _why(err)
        scan_.lost = index_counts
        n_lost = sum(index_counts.values())
        lost = f"{n_lost} messages by its index" if index_counts else "an unknown number of messages"
        result.problems.append(f"{result.path.name}: the chunk at byte {pos} is damaged ({scan_.damage}): {lost}")
    result.chunks.append(scan_)
    return nxt


def _count(messages) -> dict[int, int]:
    counts: dict[int, int] = defaultdict(int)
    for msg in messages:
        counts[msg.channel_id] += 1
    return dict(counts)


def _scan_summary(buf, result: McapScan) -> None:
    """Check the summary (CRC, channels, statistics) against the data section."""
    name = result.path.name
    bounds = _checked_summary(buf, result)
    if bounds is None:
        return
    summary_start, footer_at = bounds
    channels, chunk_indexes = {}, []
    for pos, opcode, content in _records(buf, summary_start, footer_at):
        try:
            if opcode == Opcode.CHANNEL:
                channel = _parse(Channel, content)
                channels[channel.id] = channel
            elif opcode == Opcode.STATISTICS:
                result.statistics = _parse(Statistics, content)
            elif opcode == Opcode.CHUNK_INDEX:
                chunk_indexes.append(_parse(ChunkIndex, content))
        except PARSE_ERRORS as err:
            result.problems.append(f"{name}: damaged {_opname(opcode)} record in the summary at byte {pos} "
                                   f"({_why(err)})")
    for cid, channel in channels.items():
        if cid in result.channels and result.channels[cid] != channel:
            result.problems.append(f"{name}: channel {cid} differs between the data section ({result.channels[cid].topic})"
                                   f" and the summary ({channel.topic})")
            if result.summary_crc_checked:  # the summary passed its CRC: its copy is the one written
                result.channels[cid] = channel
        elif cid not in result.channels:
            result.problems.append(f"{name}: channel {cid} ({channel.topic}) is in the summary only")
    if chunk_indexes and len(chunk_indexes) != len(result.chunks):
        result.problems.append(f"{name}: the summary indexes {len(chunk_indexes)} chunks, the data section holds "
                               f"{len(result.chunks)}")
    stats = result.statistics
    if stats is not None:
        found = {cid: n for cid, n in result.counts().items()}
        lost = result.lost()
        recorded = {cid: n for cid, n in stats.channel_message_counts.items() if n}
        for cid in sorted(set(found) | set(recorded)):
            have, want = found.get(cid, 0), recorded.get(cid, 0)
            if have != want and have + lost.get(cid, 0) != want:
                topic = result.channels[cid].topic if cid in result.channels else f"channel {cid}"
                result.problems.append(f"{name}: {topic}: the summary counts {want} messages, the chunks hold {have}")


def torn_prefix(path: str | Path, offset: int) -> list[Message]:
    """The complete messages at the start of the chunk a file is cut in (no CRC covers them:
    a cut chunk has not all its bytes); [] where the record is not a chunk or does not decode."""
    with open(path, "rb") as f:
        f.seek(offset)
        head = f.read(9)
        if len(head) < 9 or head[0] != Opcode.CHUNK:
            return []
        content = f.read()
    try:
        chunk = _parse(Chunk, content)
        return chunk_messages(chunk, allow_prefix=True)
    except PARSE_ERRORS:
        return []


def iter_messages(result: McapScan, channel_ids: set[int]):
    """Messages of the given channels from the good chunks and outside chunks, in log-time order
    (a stable merge of chunks by start time, each chunk read and checked again)."""
    chunks = sorted((c for c in result.good_chunks if channel_ids & set(c.counts)), key=lambda c: c.start_ns)
    loose = [m for m in result.loose if m.channel_id in channel_ids]
    heap: list = []
    serial = 0
    for m in loose:
        heap.append((m.log_time, serial, m))
        serial += 1
    heapq.heapify(heap)
    with open(result.path, "rb") as f:
        k = 0
        while heap or k < len(chunks):
            while k < len(chunks) and (not heap or chunks[k].start_ns <= heap[0][0]):
                for m in _read_chunk(f, result, chunks[k]):
                    if m.channel_id in channel_ids:
                        heapq.heappush(heap, (m.log_time, serial, m))
                        serial += 1
                k += 1
            if heap:
                yield heapq.heappop(heap)[2]


def _read_chunk(f, result: McapScan, chunk_scan: ChunkScan) -> list[Message]:
    f.seek(chunk_scan.offset + 9)
    try:
        return chunk_messages(_parse(Chunk, f.read(chunk_scan.length)))
    except PARSE_ERRORS as err:
        raise OSError(f"{result.path.name}: the chunk at byte {chunk_scan.offset} changed since it was checked "
                      f"({_why(err)})") from None


def _opname(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower()
    except ValueError:
        return f"opcode {opcode:#04x}"


def _why(err: Exception) -> str:
    text = str(err).splitlines()[0] if str(err) else ""
    return f"{type(err).__name__}: {text}" if text and type(err) is not ValueError else (text or type(err).__name__)
