"""Crash-safe, verifiable results store of study points: one SQLite file, one row per finished
point, and the claims of the points being computed.

A row is keyed by the SHA-256 of everything that determines the point's result (see
`drillstring.studies.keys.point_key`) and committed the moment the point finishes, in WAL mode
with full synchronisation, so a study killed at any instant loses at most the points that were
still running (a batch of fast points, see `drillstring.studies.PointFunction.chunk`, is
committed together). ``computations`` counts how often a key was computed (a rerun that reuses
the store never computes a stored point again, so it stays 1); ``finished`` is the time of the
first commit (seconds since the epoch).

Verification: each row carries ``checksum``, the SHA-256 of its key, inputs, status and result
text. Opening a store runs SQLite's ``quick_check`` and checks the file's application id,
format number and tables; reading a row checks its checksum and its JSON. A store that fails
any of these (a damaged page, a row edited by hand, a foreign or older schema, bad JSON) is
refused as a whole with an `InputError` naming its path and what to do: it is never reused and
never half-read. (Recomputing only the bad rows would hide damage whose extent nobody knows.)

Claims: before computing a point a study claims it (owner = host, pid and a random token,
``expires`` = now + `LEASE` s, renewed every `LEASE` / 4 s while the study lives); the result's
commit drops the claim. Another study skips a live claim and waits for its result; a claim
whose lease expired, or whose owner on this host no longer exists, is taken over. So two
studies on one store compute every point once, and a killed study's points are picked up.

The commands put the store beside their outputs: `DEFAULT_NAME` in the folder of the dataset
(``sweep``, ``design``) or in the output folder (``reproduce``); ``--store PATH`` overrides it.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from drillstring.errors import InputError

#: file name of the store beside a study's outputs
DEFAULT_NAME = "drillstring-store.sqlite"

#: SQLite ``application_id`` ("DSST") and ``user_version`` (format) of a drillstring store
APPLICATION_ID = 0x44535354
FORMAT = 2

#: lease of a claim [s]: a claim not renewed for this long is taken over by another study
LEASE = 60.0

#: seconds a connection waits for another one's write lock
BUSY_TIMEOUT = 60.0

TABLES = {
    "points": """CREATE TABLE points (
        key TEXT PRIMARY KEY,
        point TEXT NOT NULL,
        status TEXT NOT NULL,
        result TEXT NOT NULL,
        checksum TEXT NOT NULL,
        computations INTEGER NOT NULL DEFAULT 1,
        finished REAL NOT NULL,
        wall_time REAL,
        worker TEXT NOT NULL)""",
    "claims": """CREATE TABLE claims (
        key TEXT PRIMARY KEY,
        owner TEXT NOT NULL,
        host TEXT NOT NULL,
        pid INTEGER NOT NULL,
        expires REAL NOT NULL)""",
}
COLUMNS = {
    "points": (
        "key",
        "point",
        "status",
        "result",
        "checksum",
        "computations",
        "finished",
        "wall_time",
        "worker",
    ),
    "claims": ("key", "owner", "host", "pid", "expires"),
}
#: the schema objects of a store (type, name): its tables and their primary keys' indexes; a
#: store holding anything else (a trigger that deletes rows, a view, another index) is refused
OBJECTS = frozenset(
    [("table", name) for name in TABLES] + [("index", f"sqlite_autoindex_{n}_1") for n in TABLES]
)
#: longest reason quoted from SQLite in a damaged store's message [characters]
MAX_REASON = 200


def default_store_path(output: str | Path) -> Path:
    """The store beside ``output``: `DEFAULT_NAME` in its folder (or in it, for a folder)."""
    output = Path(output)
    folder = output if output.is_dir() or not output.suffix else output.parent
    return folder / DEFAULT_NAME


def checksum(key: str, point: str, status: str, result: str) -> str:
    """SHA-256 of a row's content (key, inputs, status and result text)."""
    return hashlib.sha256("\n".join((key, point, status, result)).encode()).hexdigest()


def _alive(host: str, pid: int) -> bool:
    """False only for an owner on this host whose process no longer exists."""
    if host != socket.gethostname():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


class Store:
    """SQLite store of finished study points and claims (see the module docstring)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise InputError(
                f"store = '{self.path}' is invalid: cannot create its folder ({error})"
            ) from None
        self.host, self.pid = socket.gethostname(), os.getpid()
        self.owner = f"{self.host}:{self.pid}:{uuid.uuid4().hex[:12]}"
        self._db = self._connect()
        with self._guard():
            self._check_or_create()
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")

    def _connect(self) -> sqlite3.Connection:
        try:
            return sqlite3.connect(
                self.path, timeout=BUSY_TIMEOUT, isolation_level=None, check_same_thread=False
            )
        except (OSError, sqlite3.Error) as error:
            raise InputError(
                f"store = '{self.path}' is invalid: cannot open it as an SQLite file ({error})"
            ) from None

    def damaged(self, reason: str) -> InputError:
        """The error for a store that cannot be trusted: its path, why (the first problem, at
        most `MAX_REASON` characters) and what to do."""
        first = " ".join(reason.strip().splitlines()[0].split()) if reason.strip() else "?"
        if len(first) > MAX_REASON:
            first = first[: MAX_REASON - 3].rstrip() + "..."
        return InputError(
            f"store '{self.path}' is damaged ({first}): move "
            f"it away or delete it to recompute its points"
        )

    @contextmanager
    def _guard(self) -> Iterator[None]:
        """Turn SQLite's errors into `InputError`: `damaged` for a file it cannot read as a
        store, a plain one for a store it cannot lock, open or write."""
        try:
            yield
        except sqlite3.DatabaseError as error:
            text = " ".join(str(error).split())
            if isinstance(error, sqlite3.OperationalError) and any(
                word in text
                for word in ("locked", "busy", "readonly", "unable to open", "disk I/O", "full")
            ):
                raise InputError(
                    f"store '{self.path}' cannot be used ({text}): it must be a "
                    f"writable file that no other program holds locked for "
                    f"{BUSY_TIMEOUT:g} s"
                ) from None
            raise self.damaged(text) from None

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """One write transaction, taken at once (BEGIN IMMEDIATE: no lock upgrade deadlock). A
        transaction that a signal left open (a KeyboardInterrupt between BEGIN and the block, or
        before its COMMIT) is rolled back first: its rows were never committed, so nothing
        finished is lost, and the store stays usable for the claims' release and the rerun."""
        with self._guard():
            if self._db.in_transaction:
                self._db.execute("ROLLBACK")
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def _check_or_create(self) -> None:
        check = [row[0] for row in self._db.execute("PRAGMA quick_check")]
        if check != ["ok"]:
            raise self.damaged(str(check[0]) if check else "quick_check returned nothing")
        with self._transaction() as db:
            tables = {
                name: sql
                for name, sql in db.execute(
                    "SELECT name, sql FROM sqlite_master WHERE type = 'table'"
                )
            }
            identity = (
                db.execute("PRAGMA application_id").fetchone()[0],
                db.execute("PRAGMA user_version").fetchone()[0],
            )
            if not tables and identity == (0, 0):
                for sql in TABLES.values():
                    db.execute(sql)
                db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                db.execute(f"PRAGMA user_version = {FORMAT}")
                return
            columns = {
                name: tuple(row[1] for row in db.execute(f"PRAGMA table_info({name})"))
                for name in tables
            }
            objects = set(db.execute("SELECT type, name FROM sqlite_master"))
            unknown = sorted(f"{kind} '{name}'" for kind, name in objects - OBJECTS)
            if unknown:
                raise InputError(
                    f"store '{self.path}' has a foreign schema: it holds {unknown[0]}"
                    + (f" and {len(unknown) - 1} more object(s)" if len(unknown) > 1 else "")
                    + ", which a drillstring store never has: move it away or delete it to "
                    "recompute, or name another file with --store"
                )
            if identity != (APPLICATION_ID, FORMAT) or columns != COLUMNS:
                raise InputError(
                    f"store '{self.path}' has a foreign schema (application id {identity[0]}, "
                    f"format {identity[1]}, tables {sorted(tables)}; expected a drillstring "
                    f"store of format {FORMAT}): move it away or delete it to recompute, or "
                    f"name another file with --store"
                )

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    def get_many(self, keys: list[str]) -> dict[str, dict[str, Any]]:
        """Stored results (parsed JSON) of those ``keys`` that are present, each verified
        against its checksum (a failure raises `damaged`)."""
        found: dict[str, dict[str, Any]] = {}
        with self._guard():
            for start in range(0, len(keys), 500):
                chunk = keys[start : start + 500]
                marks = ",".join("?" * len(chunk))
                for key, point, status, text, stored in self._db.execute(
                    f"SELECT key, point, status, result, checksum FROM points "
                    f"WHERE key IN ({marks})",
                    chunk,
                ):
                    found[key] = self._verified(key, point, status, text, stored)
        return found

    def _verified(
        self, key: object, point: object, status: object, text: object, stored: object
    ) -> dict[str, Any]:
        if (
            not (
                isinstance(key, str)
                and isinstance(point, str)
                and isinstance(status, str)
                and isinstance(text, str)
                and isinstance(stored, str)
            )
            or checksum(key, point, status, text) != stored
        ):
            raise self.damaged(f"the row of key {str(key)[:16]}... fails its checksum")
        try:
            result = json.loads(text)
        except ValueError as error:
            raise self.damaged(
                f"the row of key {str(key)[:16]}... holds bad JSON: {error}"
            ) from None
        if not isinstance(result, dict) or result.get("status") != status:
            raise self.damaged(f"the row of key {str(key)[:16]}... is not a point result")
        return result

    def count(self, keys: list[str]) -> int:
        """How many of ``keys`` have a stored result."""
        total = 0
        with self._guard():
            for start in range(0, len(keys), 500):
                chunk = keys[start : start + 500]
                marks = ",".join("?" * len(chunk))
                total += self._db.execute(
                    f"SELECT COUNT(*) FROM points WHERE key IN ({marks})", chunk
                ).fetchone()[0]
        return int(total)

    def put(self, rows: list[tuple[str, dict[str, Any], str, str, float | None]]) -> None:
        """Commit finished points, each (key, inputs, status, result as JSON text, wall time),
        in one transaction now, and drop their claims; a key stored before only counts one
        more computation."""
        now, worker = time.time(), f"{self.host}:{self.pid}"
        values = []
        for key, point, status, result, wall_time in rows:
            text = json.dumps(point, sort_keys=True)
            values.append(
                (
                    key,
                    text,
                    status,
                    result,
                    checksum(key, text, status, result),
                    now,
                    wall_time,
                    worker,
                )
            )
        with self._transaction() as db:
            db.executemany(
                "INSERT INTO points (key, point, status, result, checksum, computations, "
                "finished, wall_time, worker) VALUES (?, ?, ?, ?, ?, 1, ?, ?, ?) "
                "ON CONFLICT(key) DO UPDATE SET computations = computations + 1",
                values,
            )
            db.executemany("DELETE FROM claims WHERE key = ?", [(row[0],) for row in rows])

    def claim(self, keys: list[str]) -> tuple[list[str], list[str]]:
        """Claim those of ``keys`` that are neither stored nor claimed by a live owner, for
        `LEASE` s. Returns (claimed, stored): the keys now ours and those found stored."""
        claimed, stored = [], []
        now = time.time()
        with self._guard():  # a claim lost to a power failure costs nothing: no fsync for it
            self._db.execute("PRAGMA synchronous=NORMAL")
        try:
            with self._transaction() as db:
                for key in keys:
                    if db.execute("SELECT 1 FROM points WHERE key = ?", (key,)).fetchone():
                        stored.append(key)
                        continue
                    row = db.execute(
                        "SELECT owner, host, pid, expires FROM claims WHERE key = ?", (key,)
                    ).fetchone()
                    if (
                        row is not None
                        and row[0] != self.owner
                        and row[3] > now
                        and _alive(row[1], row[2])
                    ):
                        continue
                    db.execute(
                        "INSERT OR REPLACE INTO claims (key, owner, host, pid, expires) "
                        "VALUES (?, ?, ?, ?, ?)",
                        (key, self.owner, self.host, self.pid, now + LEASE),
                    )
                    claimed.append(key)
        finally:
            with self._guard():
                self._db.execute("PRAGMA synchronous=FULL")
        return claimed, stored

    def release(self) -> None:
        """Drop this store object's claims (of points it did not finish)."""
        with self._transaction() as db:
            db.execute("DELETE FROM claims WHERE owner = ?", (self.owner,))

    @contextmanager
    def leases(self) -> Iterator[None]:
        """Within the block a thread renews this store object's claims every `LEASE` / 4 s;
        at its end the claims left are dropped."""
        stop = threading.Event()

        def renew() -> None:
            db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT, isolation_level=None)
            try:
                while not stop.wait(LEASE / 4):
                    db.execute(
                        "UPDATE claims SET expires = ? WHERE owner = ?",
                        (time.time() + LEASE, self.owner),
                    )
            except sqlite3.Error:  # the main thread reports a store that fails
                pass
            finally:
                db.close()

        thread = threading.Thread(target=renew, name="drillstring-store-leases", daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
            self.release()

    def rows(self) -> list[dict[str, Any]]:
        """Every row (key, point, status, computations, finished, wall_time, worker)."""
        with self._guard():
            cursor = self._db.execute(
                "SELECT key, point, status, computations, finished, "
                "wall_time, worker FROM points ORDER BY finished"
            )
            names = [c[0] for c in cursor.description]
            return [
                dict(zip(names, row, strict=True)) | {"point": json.loads(row[1])} for row in cursor
            ]

    def __len__(self) -> int:
        with self._guard():
            return int(self._db.execute("SELECT COUNT(*) FROM points").fetchone()[0])
