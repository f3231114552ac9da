"""Typed async access to the three tables; the only module that writes SQL.

Every method opens its own short transaction, so callers (routers, the
recorder, the WebSocket endpoint) never hold a database session across an
``await`` on the network.

On SQLite every write goes through one lock. SQLite has a single writer
anyway, and pooled connections contending for it fail with "database is
locked" instead of waiting when a deferred transaction must upgrade: the
soak benchmark (50 headsets connecting at once) lost session starts that
way. Waiting on an asyncio lock costs nothing and never fails; Postgres,
with real concurrent writers, takes no lock.

Frame rows, the one write on the hot path, skip the ORM: they go to the
driver as one ``executemany`` of positional tuples (see :class:`_FrameInsert`),
which costs about a third of the CPU per row of an ORM bulk insert of dicts
(``bench/recorder.py``).
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Mapping, Sequence
from datetime import datetime
from operator import itemgetter
from typing import Any

from sqlalchemy import Boolean, Float, Integer, String, delete, func, insert, select, update
from sqlalchemy.engine import Dialect
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from ..errors import ArcRdwError
from ..records import FRAME_RECORD_FIELDS, FrameRecord
from .database import create_database
from .models import FrameRow, LayoutRow, SessionRow

__all__ = ["DuplicateLayout", "Store"]

#: Frame rows read per query when streaming a recording: large enough that the
#: round trips do not dominate, small enough to keep memory flat.
_FRAME_PAGE = 2_000


class DuplicateLayout(ArcRdwError):
    """Raised when a layout is inserted under a name that is taken."""


#: Column types whose values (str, int, float, bool, None) every driver binds
#: as they are, so frame rows can skip SQLAlchemy's bind processing. (On SQLite
#: its processors for these turn an int into a float, which a REAL column does
#: anyway, and check that a Boolean is a bool before storing it as 0 or 1, as
#: sqlite3 stores a bool; a record's ``replied`` is always a bool.) A column of
#: another type (a TypeDecorator, a date) makes :class:`_FrameInsert` refuse
#: to start rather than bind its values wrongly.
_PLAIN_TYPES = (String, Integer, Float, Boolean)


class _FrameInsert:
    """The frames INSERT for one dialect, built once, and its parameters' shape.

    The statement is SQLAlchemy's own ``insert(frames)`` compiled for the
    dialect, so the placeholders are right for any driver (``?`` for
    aiosqlite, ``$1`` for asyncpg, ``%(name)s`` for psycopg); it is then run
    with ``exec_driver_sql``, which hands the rows to the driver's
    ``executemany`` untouched. A positional dialect gets tuples in the
    statement's column order (a :class:`FrameRecord` as it is, when that is
    :data:`FRAME_RECORD_FIELDS` order), a named one gets dicts.
    """

    def __init__(self, dialect: Dialect) -> None:
        table = FrameRow.metadata.tables[FrameRow.__tablename__]
        columns = {column.name: column for column in table.columns}
        if set(columns) != set(FRAME_RECORD_FIELDS):
            raise RuntimeError("the frames table and FrameRecord have different columns")
        for name, column in columns.items():
            if not isinstance(column.type, _PLAIN_TYPES):
                raise RuntimeError(f"frames.{name} needs bind processing; extend _FrameInsert")
        compiled = insert(table).compile(dialect=dialect)
        self.sql = str(compiled)
        self.positional = bool(compiled.positional)
        order = tuple(compiled.positiontup or ()) if self.positional else tuple(compiled.binds)
        if set(order) != set(FRAME_RECORD_FIELDS) or len(order) != len(FRAME_RECORD_FIELDS):
            raise RuntimeError(f"unexpected parameters in {self.sql!r}: {order}")
        #: Column names in the statement's parameter order.
        self.order = order
        #: A record or tuple (FRAME_RECORD_FIELDS order) to the statement's order;
        #: None when they agree.
        index = [FRAME_RECORD_FIELDS.index(name) for name in order]
        self._reorder = None if index == list(range(len(index))) else itemgetter(*index)
        self._from_mapping = itemgetter(*order)

    def parameters(
        self, rows: Sequence[Sequence[Any]] | Sequence[Mapping[str, Any]]
    ) -> Sequence[Sequence[Any]] | Sequence[Mapping[str, Any]]:
        """``rows`` as the driver's executemany takes them (no copy in the usual case)."""
        if isinstance(rows[0], Mapping):
            mappings: Sequence[Mapping[str, Any]] = rows  # type: ignore[assignment]
            if not self.positional:
                return mappings
            get = self._from_mapping
            return [get(row) for row in mappings]
        tuples: Sequence[Sequence[Any]] = rows  # type: ignore[assignment]
        if not self.positional:
            return [dict(zip(FRAME_RECORD_FIELDS, row, strict=True)) for row in tuples]
        if self._reorder is None:
            return tuples
        reorder = self._reorder
        return [reorder(row) for row in tuples]


class Store:
    """The database, opened by :meth:`open` and closed by :meth:`close`."""

    def __init__(self, engine: AsyncEngine) -> None:
        self.engine = engine
        self._sessions = async_sessionmaker(engine, expire_on_commit=False)
        self._write_lock: contextlib.AbstractAsyncContextManager[Any] = (
            asyncio.Lock() if engine.dialect.name == "sqlite" else contextlib.nullcontext()
        )
        self._frame_insert = _FrameInsert(engine.dialect)

    @contextlib.asynccontextmanager
    async def _write(self) -> AsyncIterator[AsyncSession]:
        """A write transaction, one at a time on SQLite (see the module docstring)."""
        async with self._write_lock, self._sessions() as db, db.begin():
            yield db

    @classmethod
    async def open(cls, database_url: str) -> Store:
        """Open ``database_url``, creating the tables if needed."""
        return cls(await create_database(database_url))

    async def close(self) -> None:
        """Close every pooled connection."""
        await self.engine.dispose()

    # ------------------------------------------------------------- layouts
    async def list_layouts(self) -> list[LayoutRow]:
        """Every layout, by name."""
        async with self._sessions() as db:
            return list((await db.scalars(select(LayoutRow).order_by(LayoutRow.name))).all())

    async def get_layout(self, name: str) -> LayoutRow | None:
        async with self._sessions() as db:
            return await db.get(LayoutRow, name)

    async def insert_layout(self, row: LayoutRow) -> LayoutRow:
        """Insert ``row``; raises :class:`DuplicateLayout` if the name is taken."""
        async with self._write_lock, self._sessions() as db:
            db.add(row)
            try:
                await db.commit()
            except IntegrityError as exc:
                raise DuplicateLayout(f"a layout named {row.name!r} exists") from exc
        return row

    async def update_layout(
        self, name: str, *, document: str, digest: str, description: str, updated_at: datetime
    ) -> LayoutRow | None:
        """Replace a layout's document; None when there is no such layout."""
        async with self._write() as db:
            row = await db.get(LayoutRow, name)
            if row is None:
                return None
            row.document = document
            row.digest = digest
            row.description = description
            row.updated_at = updated_at
        return row

    async def upsert_layout(self, row: LayoutRow) -> None:
        """Insert ``row`` or overwrite the layout of that name, keeping its created_at."""
        async with self._write() as db:
            existing = await db.get(LayoutRow, row.name)
            if existing is None:
                db.add(row)
            elif existing.digest != row.digest or existing.builtin != row.builtin:
                existing.document = row.document
                existing.digest = row.digest
                existing.description = row.description
                existing.builtin = row.builtin
                existing.updated_at = row.updated_at

    async def delete_layout(self, name: str) -> bool:
        """Delete a layout; False when there was none."""
        async with self._write() as db:
            result = await db.execute(delete(LayoutRow).where(LayoutRow.name == name))
        return bool(getattr(result, "rowcount", 0))

    # ------------------------------------------------------------ sessions
    async def insert_session(self, row: SessionRow) -> None:
        async with self._write() as db:
            db.add(row)

    async def end_session(
        self, session_id: str, *, ended_at: datetime, reason: str, frame_count: int
    ) -> None:
        """Mark a session ended (idempotent: the first end wins)."""
        async with self._write() as db:
            await db.execute(
                update(SessionRow)
                .where(SessionRow.id == session_id, SessionRow.ended_at.is_(None))
                .values(ended_at=ended_at, end_reason=reason[:300], frame_count=frame_count)
            )

    async def list_sessions(self, *, limit: int, offset: int) -> tuple[list[SessionRow], int]:
        """A page of sessions, newest first, and the total count."""
        async with self._sessions() as db:
            total = int(await db.scalar(select(func.count()).select_from(SessionRow)) or 0)
            rows = await db.scalars(
                select(SessionRow)
                .order_by(SessionRow.started_at.desc(), SessionRow.id.desc())
                .limit(limit)
                .offset(offset)
            )
            return list(rows.all()), total

    async def get_session(self, session_id: str) -> SessionRow | None:
        async with self._sessions() as db:
            return await db.get(SessionRow, session_id)

    # -------------------------------------------------------------- frames
    async def insert_frames(
        self, rows: Sequence[FrameRecord] | Sequence[Sequence[Any]] | Sequence[Mapping[str, Any]]
    ) -> None:
        """Insert frame rows in one transaction, one driver ``executemany``.

        ``rows`` are :class:`FrameRecord` instances (or tuples of the same
        values in :data:`FRAME_RECORD_FIELDS` order), or all mappings of
        column name to value (``FrameRecord.as_row()``). Values go to the
        driver as they are (str, int, float, bool or None, as a record holds
        them), without SQLAlchemy's type processing; see ``_PLAIN_TYPES``.
        """
        if not rows:
            return
        frame_insert = self._frame_insert
        parameters = frame_insert.parameters(rows)
        async with self._write_lock, self.engine.begin() as connection:
            await connection.exec_driver_sql(frame_insert.sql, parameters)

    async def iter_frames(self, session_id: str) -> AsyncIterator[FrameRecord]:
        """A session's frame rows in ``seq`` order, read page by page."""
        after = -1
        while True:
            # Shielded: a client that disconnects mid-download cancels the
            # stream, and a query cancelled half-way can leave its pooled
            # connection unusable; the page is cheap to finish instead.
            page = await asyncio.shield(self._frame_page(session_id, after))
            make = FrameRecord._make
            for values in page:
                yield make(values)
            if len(page) < _FRAME_PAGE:
                return
            after = page[-1][1]  # seq

    async def _frame_page(self, session_id: str, after: int) -> list[tuple[Any, ...]]:
        columns = [getattr(FrameRow, name) for name in FRAME_RECORD_FIELDS]
        async with self._sessions() as db:
            result = await db.execute(
                select(*columns)
                .where(FrameRow.session_id == session_id, FrameRow.seq > after)
                .order_by(FrameRow.seq)
                .limit(_FRAME_PAGE)
            )
            return [tuple(row) for row in result.all()]
