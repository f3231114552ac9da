"""Frame rows packed into chunks: the recording's storage format, free of I/O.

A recording is stored as **chunks**, one database row per run of a session's
consecutive frame rows, instead of one database row per frame. Writing a
database row costs the same whether it holds one frame or a thousand, and
recording every pose a server steps is the one write on its hot path: with a
row per frame, the aiosqlite thread binding 23 parameters per frame and
SQLite updating a ``(session_id, seq)`` index per frame cost more server CPU
than everything else done for a pose beyond the transport. Packed, the
columns of a batch are converted by numpy in a few calls and a chunk is one
blob handed to the driver.

Format 1 (:data:`FORMAT`) is a little-endian array of :data:`ROW`, one
element per frame row, in ``seq`` order:

* ``seq``: int64.
* ``values``: the 18 float fields of :class:`~server.records.FrameRecord`,
  float64, in the order of :data:`FLOAT_FIELDS` (the record's field order).
  Every value is stored bit for bit: negative zero, subnormals and NaN
  payloads come back as they went in.
* ``reset_state``, ``reset_direction``: uint8 codes in
  :data:`RESET_STATES` and :data:`RESET_DIRECTIONS` (whose code 0 is None).
  A string outside these vocabularies raises :class:`ChunkError` rather
  than being stored as something else.
* ``flags``: bit 0 is ``replied``; bit 1 + i says the i-th of
  :data:`OPTIONAL_FIELDS` holds a number rather than None (its float is then
  0.0). A mask, not NaN for None: the protocol forbids NaN in a frame, but a
  record is written before its frame is validated for sending, so an engine
  bug that produced NaN would be recorded as NaN, not hidden as a null.

``session_id`` is not repeated per row: it is the chunk's key, with the
first and last ``seq``, the row count and the format number, which is stored
with every chunk so a later format can be read next to this one.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain, pairwise, repeat
from typing import Any, Final, NamedTuple, cast

import numpy as np
from numpy.typing import NDArray

from protocol.messages import ResetState, TurnDirection

from ..records import FRAME_RECORD_FIELDS, FrameRecord

__all__ = [
    "FLOAT_FIELDS",
    "FORMAT",
    "MAX_CHUNK_ROWS",
    "OPTIONAL_FIELDS",
    "RESET_DIRECTIONS",
    "RESET_STATES",
    "ROW",
    "Chunk",
    "ChunkError",
    "decode",
    "encode",
    "records",
]

#: The chunk format this module writes (and the only one it reads so far).
FORMAT: Final = 1
#: Most frame rows in one chunk: a session's longer run is split, so reading a
#: recording back needs at most this many rows of one chunk in memory.
MAX_CHUNK_ROWS: Final = 4096

#: ``reset_state`` by code (the protocol's ResetState, in its order).
RESET_STATES: Final[tuple[ResetState, ...]] = ("none", "started", "progress", "done")
#: ``reset_direction`` by code; 0 is no direction (state "none").
RESET_DIRECTIONS: Final[tuple[TurnDirection | None, ...]] = (
    None,
    "clockwise",
    "counterclockwise",
)
#: Float fields that may be None, each with a presence bit in ``flags``.
OPTIONAL_FIELDS: Final = ("reset_target_yaw", "reset_progress")
_NOT_FLOATS = ("session_id", "seq", "reset_state", "reset_direction", "replied")
#: The record's float fields in record order: the columns of ``values``.
FLOAT_FIELDS: Final = tuple(name for name in FRAME_RECORD_FIELDS if name not in _NOT_FLOATS)
#: Float fields that are never None.
_REQUIRED_FLOATS = tuple(name for name in FLOAT_FIELDS if name not in OPTIONAL_FIELDS)

#: One frame row of a format-1 chunk (155 bytes, packed, little-endian).
ROW: Final = np.dtype(
    [
        ("seq", "<i8"),
        ("values", "<f8", (len(FLOAT_FIELDS),)),
        ("reset_state", "u1"),
        ("reset_direction", "u1"),
        ("flags", "u1"),
    ]
)
_REPLIED = 1

_STATE_CODES: dict[object, int] = {name: code for code, name in enumerate(RESET_STATES)}
_DIRECTION_CODES: dict[object, int] = {name: code for code, name in enumerate(RESET_DIRECTIONS)}
_STATE_NAMES = np.array(RESET_STATES, dtype=object)
_DIRECTION_NAMES = np.array(RESET_DIRECTIONS, dtype=object)

_INDEX = {name: i for i, name in enumerate(FRAME_RECORD_FIELDS)}
_SESSION, _SEQ, _STATE, _DIRECTION, _REPLIED_FIELD = (_INDEX[name] for name in _NOT_FLOATS)
_REQUIRED_INDEX = [_INDEX[name] for name in _REQUIRED_FLOATS]
_OPTIONAL_INDEX = [_INDEX[name] for name in OPTIONAL_FIELDS]
#: Where each float field's column sits in ``values``.
_REQUIRED_COLUMNS = [FLOAT_FIELDS.index(name) for name in _REQUIRED_FLOATS]
_OPTIONAL_COLUMNS = [FLOAT_FIELDS.index(name) for name in OPTIONAL_FIELDS]

if {*_NOT_FLOATS, *FLOAT_FIELDS} != set(FRAME_RECORD_FIELDS) or len(FRAME_RECORD_FIELDS) != len(
    _NOT_FLOATS
) + len(FLOAT_FIELDS):  # pragma: no cover - a FrameRecord change must come with a new format
    raise RuntimeError("FrameRecord's fields changed; give the chunk format a new version")


class ChunkError(ValueError):
    """A frame row that cannot be stored exactly, or a chunk that cannot be read."""


class Chunk(NamedTuple):
    """One database row of ``frame_chunks``, in the table's column order."""

    session_id: str
    first_seq: int
    last_seq: int
    row_count: int
    encoding: int
    data: bytes


def encode(rows: Sequence[Sequence[Any]]) -> list[Chunk]:
    """``rows`` (records, or tuples in FRAME_RECORD_FIELDS order) as chunks.

    One chunk per session (of at most :data:`MAX_CHUNK_ROWS` rows; a longer
    run is split), sessions in order of first appearance, each chunk's rows
    sorted by ``seq``. Rows of several sessions may be interleaved.

    Raises :class:`ChunkError` for what would not come back as it was given:
    a row of the wrong length, a seq that is not an integer (or a duplicate
    seq of a session within ``rows``), a None where a float is required, a
    reset state or direction outside the protocol's vocabulary, a
    ``replied`` that is not a bool.

    >>> from server.records import FrameRecord
    >>> r = FrameRecord("s", 7, 0.1, 1.7e9, 1.0, 2.0, 90.0, 0.0, 0.0, 0.0, 1.0, 2.0, 90.0,
    ...                 1.0, 1.0, 0.0, 0.0, "none", None, None, None, 0.2, True)
    >>> (chunk,) = encode([r, r._replace(seq=5)])
    >>> chunk[:5], len(chunk.data) == 2 * ROW.itemsize
    (('s', 5, 7, 2, 1), True)
    >>> [x.seq for x in records("s", decode(chunk.encoding, chunk.row_count, chunk.data))]
    [5, 7]
    """
    n = len(rows)
    if n == 0:
        return []
    try:
        columns = list(zip(*rows, strict=True))
    except ValueError:
        raise ChunkError("frame rows of different lengths") from None
    if len(columns) != len(FRAME_RECORD_FIELDS):
        raise ChunkError(f"a frame row has {len(columns)} values, not {len(FRAME_RECORD_FIELDS)}")

    table = np.empty(n, ROW)
    seq = np.asarray(columns[_SEQ])
    if seq.dtype.kind != "i":  # floats, bools, or ints beyond int64
        raise ChunkError(f"seq must be an int within int64, got {seq.dtype} values")
    table["seq"] = seq
    values = table["values"]
    values[:, _REQUIRED_COLUMNS] = _floats([columns[i] for i in _REQUIRED_INDEX]).T
    flags = _bools(columns[_REPLIED_FIELD])
    for bit, (index, column) in enumerate(zip(_OPTIONAL_INDEX, _OPTIONAL_COLUMNS, strict=True)):
        present, numbers = _optional_floats(columns[index])
        values[:, column] = numbers
        flags |= present.astype(np.uint8) << (bit + 1)
    table["flags"] = flags
    table["reset_state"] = _codes(columns[_STATE], _STATE_CODES, "reset_state")
    table["reset_direction"] = _codes(columns[_DIRECTION], _DIRECTION_CODES, "reset_direction")
    return _split(columns[_SESSION], table)


def _floats(columns: list[tuple[Any, ...]]) -> NDArray[np.float64]:
    """Columns that must all be numbers as a (k, n) float64 array."""
    n = len(columns[0])
    # fromiter over the chained columns: no shape discovery, a fifth cheaper
    # than np.array of the tuples.
    block = np.fromiter(chain.from_iterable(columns), "<f8", count=len(columns) * n)
    if np.isnan(block).any():
        # numpy turns None into NaN: tell a real NaN (kept) from a None (refused).
        for name, column in zip(_REQUIRED_FLOATS, columns, strict=True):
            if None in column:
                raise ChunkError(f"{name} is None; it must be a number")
    return block.reshape(len(columns), n)


def _optional_floats(column: tuple[Any, ...]) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """A column of numbers or None: which rows hold a number, and the numbers (0.0 for None)."""
    n = len(column)
    missing = column.count(None)
    if missing == n:
        return np.zeros(n, dtype=bool), np.zeros(n)
    numbers = np.array(column, dtype="<f8")  # None becomes NaN
    if missing == 0:
        return np.ones(n, dtype=bool), numbers
    absent = np.isnan(numbers)
    if int(absent.sum()) != missing:  # NaN values too: ask each value
        absent = np.array([value is None for value in column])
    numbers[absent] = 0.0
    return ~absent, numbers


def _bools(column: tuple[Any, ...]) -> NDArray[np.uint8]:
    flags = np.asarray(column)
    if flags.dtype != np.bool_:
        raise ChunkError(f"replied must be a bool, got {flags.dtype} values")
    return flags.astype(np.uint8)


def _codes(column: tuple[Any, ...], codes: dict[object, int], name: str) -> NDArray[np.uint8]:
    try:
        return np.fromiter(map(codes.__getitem__, column), np.uint8, count=len(column))
    except (KeyError, TypeError):
        pass
    for value in column:
        try:
            codes[value]
        except (KeyError, TypeError):
            known = ", ".join(map(repr, codes))
            raise ChunkError(f"{name} {value!r} is not one of {known}") from None
    raise AssertionError("unreachable")  # pragma: no cover


def _split(sessions: tuple[Any, ...], table: NDArray[Any]) -> list[Chunk]:
    """``table`` (in arrival order) as chunks: grouped by session, sorted by seq."""
    n = len(sessions)
    first = sessions[0]
    if sessions.count(first) == n:  # the usual batch of a quiet server: one session
        names = [first]
        keys = None
        seq = table["seq"]
        if n > 1 and not bool((seq[1:] > seq[:-1]).all()):
            table = table[np.argsort(seq, kind="stable")]
        starts = [0]
    else:
        names = list(dict.fromkeys(sessions))
        index = {name: i for i, name in enumerate(names)}
        keys = np.array(list(map(index.__getitem__, sessions)))
        order = np.lexsort((table["seq"], keys))
        table = table[order]
        keys = keys[order]
        starts = [0, *(np.flatnonzero(keys[1:] != keys[:-1]) + 1).tolist()]
    for name in names:
        if type(name) is not str:
            raise ChunkError(f"session_id must be a str, got {name!r}")
    seq = table["seq"]
    if n > 1:
        same = seq[1:] == seq[:-1]
        if keys is not None:
            same &= keys[1:] == keys[:-1]
        if same.any():
            at = int(np.flatnonzero(same)[0])
            session = names[0] if keys is None else names[int(keys[at])]
            raise ChunkError(f"seq {int(seq[at])} of session {session!r} is given twice")
    stops = [*starts[1:], n]
    # One tobytes and byte slices: numpy slicing per chunk cost more than the
    # rows of a chunk when a batch holds a few rows of each of 100 sessions.
    seqs = seq.tolist()
    data = table.tobytes()
    size = ROW.itemsize
    chunks: list[Chunk] = []
    append = chunks.append
    for name, start, stop in zip(names, starts, stops, strict=True):
        if stop - start > MAX_CHUNK_ROWS:
            bounds = [*range(start, stop, MAX_CHUNK_ROWS), stop]
        else:
            bounds = [start, stop]
        for a, b in pairwise(bounds):
            append(_new_chunk(name, seqs[a], seqs[b - 1], b - a, FORMAT, data[a * size : b * size]))
    return chunks


def _new_chunk(
    session_id: str, first_seq: int, last_seq: int, row_count: int, encoding: int, data: bytes
) -> Chunk:
    # tuple.__new__: the NamedTuple's keyword __new__ costs more than a small chunk's rows.
    return tuple.__new__(Chunk, (session_id, first_seq, last_seq, row_count, encoding, data))


def decode(encoding: int, row_count: int, data: bytes | memoryview) -> NDArray[Any]:
    """A stored chunk's rows as an array of :data:`ROW` (sorted by seq)."""
    if encoding != FORMAT:
        raise ChunkError(f"frame chunk format {encoding} is not known to this version")
    if len(data) != row_count * ROW.itemsize:
        raise ChunkError(f"a frame chunk of {row_count} rows holds {len(data)} bytes")
    return np.frombuffer(data, dtype=ROW)


def records(session_id: str, table: NDArray[Any]) -> list[FrameRecord]:
    """Rows of :data:`ROW` as the :class:`FrameRecord` instances they were made from."""
    if len(table) == 0:
        return []
    floats = table["values"].T.tolist()
    flags = table["flags"]
    for bit, column in enumerate(_OPTIONAL_COLUMNS):
        present = flags & (2 << bit)
        if not present.all():
            numbers = np.array(floats[column], dtype=object)
            numbers[present == 0] = None
            floats[column] = numbers.tolist()
    try:
        states = _STATE_NAMES[table["reset_state"]].tolist()
        directions = _DIRECTION_NAMES[table["reset_direction"]].tolist()
    except IndexError:
        raise ChunkError("a frame chunk holds an unknown reset code") from None
    columns: list[Any] = [None] * len(FRAME_RECORD_FIELDS)
    columns[_SESSION] = [session_id] * len(table)
    columns[_SEQ] = table["seq"].tolist()
    for name, values in zip(FLOAT_FIELDS, floats, strict=True):
        columns[_INDEX[name]] = values
    columns[_STATE] = states
    columns[_DIRECTION] = directions
    columns[_REPLIED_FIELD] = (flags & _REPLIED).astype(bool).tolist()
    rows = zip(*columns, strict=True)
    return cast(list[FrameRecord], list(map(tuple.__new__, repeat(FrameRecord), rows)))
