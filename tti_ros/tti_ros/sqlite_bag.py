"""Read a rosbag2 sqlite3 storage file (.db3), every schema version rosbag2 has written.

Tables as rosbag2_storage_sqlite3 (sqlite_storage.cpp, jazzy) creates them: topics(id, name,
type, serialization_format[, offered_qos_profiles][, type_description_hash]) and messages(id,
topic_id, timestamp, data); offered_qos_profiles and type_description_hash are absent from the
oldest schemas. Opened read-only; `PRAGMA quick_check` stands in for the CRCs MCAP has.
"""
from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

SQLITE_MAGIC = b"SQLite format 3\x00"


@dataclass
class SqliteTopic:
    id: int
    name: str
    type: str
    serialization_format: str
    offered_qos_profiles: str = ""
    type_description_hash: str = ""


@dataclass
class SqliteScan:
    path: Path
    size: int
    topics: dict[int, SqliteTopic] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)  # topic id -> messages
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _connect(path: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"file:{path}?mode=ro", uri=True)


def scan(path: str | Path) -> SqliteScan:
    path = Path(path)
    result = SqliteScan(path=path, size=path.stat().st_size)
    try:
        with _connect(path) as db:
            check = db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                result.problems.append(f"{path.name}: the database fails its integrity check ({check})")
                return result
            columns = {row[1] for row in db.execute("PRAGMA table_info(topics)")}
            if not {"id", "name", "type", "serialization_format"} <= columns:
                result.problems.append(f"{path.name}: no rosbag2 topics table")
                return result
            extra = [c for c in ("offered_qos_profiles", "type_description_hash") if c in columns]
            for row in db.execute(f"SELECT id, name, type, serialization_format{''.join(', ' + c for c in extra)} "
                                  "FROM topics ORDER BY id"):
                values = dict(zip(["id", "name", "type", "serialization_format", *extra], row))
                result.topics[row[0]] = SqliteTopic(**{k: (v if v is not None else "") for k, v in values.items()})
            for topic_id, n in db.execute("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id"):
                result.counts[topic_id] = n
    except sqlite3.DatabaseError as err:
        result.problems.append(f"{path.name}: not a readable rosbag2 sqlite3 file ({err})")
    unknown = set(result.counts) - set(result.topics)
    if unknown:
        result.problems.append(f"{path.name}: {sum(result.counts[t] for t in unknown)} messages of topic ids "
                               "the topics table does not define")
    return result


def iter_messages(result: SqliteScan, topic_ids: set[int]):
    """(topic id, timestamp ns, data) of the given topics in timestamp order."""
    if not topic_ids:
        return
    marks = ",".join("?" * len(topic_ids))
    with _connect(result.path) as db:
        yield from db.execute(f"SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN ({marks}) "
                              "ORDER BY timestamp, id", sorted(topic_ids))
