"""Crash-safe results store of study points: one SQLite file, one row per finished point.

A row is keyed by the SHA-256 of everything that determines the point's result (see
`drillstring.studies.point_key`) and committed the moment the point finishes, in WAL mode with
full synchronisation, so a study killed at any instant loses at most the points that were still
running (a batch of fast points, see `drillstring.studies.PointFunction.chunk`, is committed
together). ``computations`` counts how often a key was computed (a rerun that reuses the store
never computes a stored point again, so it stays 1); ``finished`` is the time of the first
commit (seconds since the epoch).

The commands put the store beside their outputs: `DEFAULT_NAME` in the folder of the dataset
(``sweep``, ``design``) or in the output folder (``reproduce``); ``--store PATH`` overrides it.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
from pathlib import Path
from typing import Any

from drillstring.errors import InputError

#: file name of the store beside a study's outputs
DEFAULT_NAME = "drillstring-store.sqlite"

SCHEMA = """
CREATE TABLE IF NOT EXISTS points (
    key TEXT PRIMARY KEY,
    point TEXT NOT NULL,
    status TEXT NOT NULL,
    result TEXT NOT NULL,
    computations INTEGER NOT NULL DEFAULT 1,
    finished REAL NOT NULL,
    wall_time REAL,
    worker TEXT NOT NULL
)
"""


def default_store_path(output: str | Path) -> Path:
    """The store beside ``output``: `DEFAULT_NAME` in its folder (or in it, for a folder)."""
    output = Path(output)
    folder = output if output.is_dir() or not output.suffix else output.parent
    return folder / DEFAULT_NAME


class Store:
    """SQLite store of finished study points (see the module docstring)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.execute(SCHEMA)
        except (OSError, sqlite3.Error) as error:
            raise InputError(f"store = '{self.path}' is invalid: cannot open it as an SQLite "
                             f"file ({error})") from None

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    def get_many(self, keys: list[str]) -> dict[str, str]:
        """Stored results (JSON text) of those ``keys`` that are present."""
        found: dict[str, str] = {}
        for start in range(0, len(keys), 500):
            chunk = keys[start:start + 500]
            marks = ",".join("?" * len(chunk))
            for key, text in self._db.execute(
                    f"SELECT key, result FROM points WHERE key IN ({marks})", chunk):
                found[key] = text
        return found

    def put(self, rows: list[tuple[str, dict[str, Any], str, str, float | None]]) -> None:
        """Commit finished points, each (key, inputs, status, result as JSON text, wall time),
        in one transaction now; a key stored before only counts one more computation."""
        now, worker = time.time(), f"{socket.gethostname()}:{os.getpid()}"
        with self._db:  # one transaction (isolation_level=None: BEGIN explicitly)
            self._db.execute("BEGIN")
            self._db.executemany(
                "INSERT INTO points (key, point, status, result, computations, finished, "
                "wall_time, worker) VALUES (?, ?, ?, ?, 1, ?, ?, ?) "
                "ON CONFLICT(key) DO UPDATE SET computations = computations + 1",
                [(key, json.dumps(point, sort_keys=True), status, result, now, wall_time, worker)
                 for key, point, status, result, wall_time in rows])

    def rows(self) -> list[dict[str, Any]]:
        """Every row (key, point, status, computations, finished, wall_time, worker)."""
        cursor = self._db.execute("SELECT key, point, status, computations, finished, wall_time, "
                                  "worker FROM points ORDER BY finished")
        names = [c[0] for c in cursor.description]
        return [dict(zip(names, row)) | {"point": json.loads(row[1])} for row in cursor]

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM points").fetchone()[0])
