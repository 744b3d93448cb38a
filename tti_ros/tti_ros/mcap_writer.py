"""An MCAP file writer for rosbag2 bags: every CRC the format has, and chunks closed by age.

Layout (MCAP spec, profile "ros2" as rosbag2's MCAP storage plugin writes it): magic, Header,
then Schema and Channel records outside the chunks (so a damaged chunk never takes a channel
definition with it), zstd-compressed Chunks each followed by its MessageIndex records, the
"rosbag2" Metadata record (serialized_metadata, as rosbag2_storage_mcap's update_metadata
writes it), DataEnd with the CRC of the whole data section, and a summary (schemas, channels,
statistics, metadata and chunk indexes, summary offsets) whose CRC the Footer carries.

A chunk is written when its records pass `chunk_size_bytes` or when `flush()` is called (a
recorder calls it from a timer), and the file is flushed to the OS then: a writer killed
without close() loses only the messages of the open chunk (see mcap_scan and
bagio.recover_bag). rosbag2 itself writes no chunk CRCs by default (noChunkCRC); these do.
"""
from __future__ import annotations

import struct
import zlib
from collections import defaultdict
from pathlib import Path

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Message, MessageIndex,
                          Metadata, MetadataIndex, Schema, Statistics, SummaryOffset)

MAGIC = b"\x89MCAP0\r\n"
PROFILE = "ros2"
LIBRARY = "tti_ros mcap_writer (rosbag2 storage mcap layout)"
COMPRESSION = ("zstd", "none")
CHUNK_SIZE_BYTES = 1024 * 1024


class McapFileWriter:
    """Write one new MCAP file (it must not exist)."""

    def __init__(self, path: str | Path, compression: str = "zstd", chunk_size_bytes: int = CHUNK_SIZE_BYTES):
        if compression not in COMPRESSION:
            raise ValueError(f"compression = {compression!r} is not accepted: choose one of {', '.join(COMPRESSION)}")
        self._compressor = zstandard.ZstdCompressor() if compression == "zstd" else None
        self._compression = "zstd" if compression == "zstd" else ""
        self._chunk_size = chunk_size_bytes
        self._file = open(path, "xb")
        self._data_crc = 0
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        # the summary's ChunkIndex records, serialized as each chunk is written: about 110 B a chunk,
        # where the record objects took about 600 (12,000 chunks in 10 minutes of frames)
        self._chunk_index_records = bytearray()
        self._chunk_count = 0
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = defaultdict(int)
        self._start_ns: int | None = None
        self._end_ns = 0
        self._new_chunk()
        self._write_data(MAGIC)
        self._write_record(Header(profile=PROFILE, library=LIBRARY))

    # -- data section ---------------------------------------------------------------------------
    def _write_data(self, data: bytes) -> None:
        self._data_crc = zlib.crc32(data, self._data_crc)
        self._file.write(data)

    def _write_record(self, record) -> int:
        """Write one top-level record; return its offset."""
        offset = self._file.tell()
        self._write_data(_serialized(record))
        return offset

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata))
        self._channels.append(channel)
        self._write_record(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.flush()
        offset = self._write_record(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=self._file.tell() - offset, name=name))

    # -- chunks ---------------------------------------------------------------------------------
    def _new_chunk(self) -> None:
        self._chunk = RecordBuilder()
        self._chunk_index: dict[int, list[tuple[int, int]]] = defaultdict(list)
        self._chunk_times: list[int] = []

    def add_message(self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append a message to the open chunk; write the chunk if it is full."""
        self._chunk_index[channel_id].append((log_time_ns, self._chunk.count))
        Message(channel_id=channel_id, sequence=0, log_time=log_time_ns, data=data,
                publish_time=log_time_ns if publish_time_ns is None else publish_time_ns).write(self._chunk)
        self._chunk_times.append(log_time_ns)
        self._counts[channel_id] += 1
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns, log_time_ns)
        self._end_ns = max(self._end_ns, log_time_ns)
        if self._chunk.count >= self._chunk_size:
            self.flush()

    def flush(self) -> None:
        """Write the open chunk (if it holds messages) and its message indexes, then flush the file."""
        if not self._chunk_times:
            return
        records = self._chunk.end()
        body = self._compressor.compress(records) if self._compressor else records
        chunk = Chunk(compression=self._compression, data=body, message_start_time=min(self._chunk_times),
                      message_end_time=max(self._chunk_times), uncompressed_size=len(records),
                      uncompressed_crc=zlib.crc32(records))
        chunk_offset = self._write_record(chunk)
        index_start = self._file.tell()
        offsets = {}
        for channel_id, entries in self._chunk_index.items():
            offsets[channel_id] = self._write_record(MessageIndex(channel_id=channel_id, records=entries))
        self._chunk_index_records += _serialized(ChunkIndex(
            message_start_time=chunk.message_start_time, message_end_time=chunk.message_end_time,
            chunk_start_offset=chunk_offset, chunk_length=index_start - chunk_offset,
            message_index_offsets=offsets, message_index_length=self._file.tell() - index_start,
            compression=self._compression, compressed_size=len(body), uncompressed_size=len(records)))
        self._chunk_count += 1
        self._new_chunk()
        self._file.flush()

    # -- summary --------------------------------------------------------------------------------
    def close(self) -> None:
        """Write the last chunk, DataEnd (data section CRC), the summary and the Footer (summary CRC)."""
        if self._file is None:
            return
        self.flush()
        self._write_record(DataEnd(data_section_crc=self._data_crc))
        summary_start = self._file.tell()
        summary = RecordBuilder()
        offsets = []

        def group(opcode, records=(), serialized=b""):
            start = summary.count
            for record in records:
                record.write(summary)
            summary.write(serialized)
            if summary.count > start:
                offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                             group_length=summary.count - start))
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [Statistics(
            message_count=sum(self._counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0, metadata_count=len(self._metadata_indexes),
            chunk_count=self._chunk_count, message_start_time=self._start_ns or 0,
            message_end_time=self._end_ns, channel_message_counts=dict(self._counts))])
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        group(Opcode.CHUNK_INDEX, serialized=bytes(self._chunk_index_records))
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), zlib.crc32(data))
        self._file.write(data)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc).write(footer)
        self._file.write(footer.end() + MAGIC)
        self._file.close()
        self._file = None

    @property
    def time_range_ns(self) -> tuple[int, int]:
        return (self._start_ns or 0, self._end_ns)


def _serialized(record) -> bytes:
    """One MCAP record's bytes (opcode, length, content)."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()
