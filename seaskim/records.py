"""Append-only per-frame record files that stay readable after a crash.

A record file is raw little-endian float64 rows (``NAME.f64``) beside a JSON header
(``NAME.json``: column names). Rows are buffered and flushed at least every
``flush_every_s`` of wall time, so a killed process loses at most that much; a torn last row
is ignored on reading.
"""

from __future__ import annotations

import json
import os
import struct
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from seaskim.procutil import write_text_atomic


class RecordWriteError(Exception):
    """An output file could not be written (disk full, ...): ``path`` and ``reason`` say
    which and why. What was flushed before stays readable (whole rows/frames; a torn last
    one is ignored by the readers)."""

    def __init__(self, path: Path, err: OSError) -> None:
        super().__init__(f"cannot write {path}: {err.strerror or err}")
        self.path, self.reason = path, err.strerror or str(err)


class FlushingFile:
    """An append-only binary file written in batches: the buffer goes to disk when at least
    ``min_chunks`` are waiting and ``flush_every_s`` of wall time has passed (and on close).
    Write failures raise :class:`RecordWriteError` naming the file."""

    def __init__(self, path: Path, flush_every_s: float = 0.5, min_chunks: int = 256) -> None:
        self.path = path
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(path, "wb")  # noqa: SIM115 - closed in close()
        except OSError as e:
            raise RecordWriteError(path, e) from None
        self._buf: list[bytes] = []
        self._waiting = 0  # chunks in the buffer (a block of rows counts its rows)
        self._flush_every_s = flush_every_s
        self._min_chunks = min_chunks
        self._last_flush = time.monotonic()

    def write(self, chunk: bytes, chunks: int = 1) -> None:
        """Buffer ``chunk`` (``chunks``: how many of them it holds, for ``min_chunks``)."""
        self._buf.append(chunk)
        self._waiting += chunks
        if self._waiting >= self._min_chunks and \
                time.monotonic() - self._last_flush >= self._flush_every_s:
            self.flush()

    def flush(self) -> None:
        try:
            if self._buf:
                data = b"".join(self._buf)
                self._buf.clear()
                self._waiting = 0
                self._f.write(data)
            self._f.flush()
        except OSError as e:
            raise RecordWriteError(self.path, e) from None
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Flush and close; the file is closed even when the flush fails (then raises)."""
        if self._f.closed:
            return
        try:
            self.flush()
        finally:
            try:
                self._f.close()
            except OSError:
                pass  # the flush already failed and said why


class RecordWriter:
    """Write rows of floats to ``<stem>.f64`` with columns named in ``<stem>.json``."""

    def __init__(self, stem: Path, columns: Sequence[str], flush_every_s: float = 0.5,
                 meta: dict[str, object] | None = None) -> None:
        self.columns = tuple(columns)
        header = Path(f"{stem}.json")
        try:
            stem.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(header, json.dumps({"columns": self.columns, "meta": meta or {}},
                                                 indent=1))
        except OSError as e:
            raise RecordWriteError(header, e) from None
        self._file = FlushingFile(Path(f"{stem}.f64"), flush_every_s)
        self._row = struct.Struct(f"<{len(self.columns)}d")
        self._block = np.zeros((0, len(self.columns)))

    def append(self, row: Sequence[float]) -> None:
        self._file.write(self._row.pack(*row))

    def append_array(self, rows: NDArray[np.float64]) -> None:
        """Append a float64 row (or a 2-D block of rows) of this writer's columns."""
        if rows.shape[-1] != len(self.columns):
            raise ValueError(f"{rows.shape[-1]} values for {len(self.columns)} columns")
        self._file.write(rows.astype("<f8", copy=False).tobytes(),
                         rows.size // len(self.columns))

    def row_block(self, n_rows: int) -> NDArray[np.float64]:
        """A block of ``n_rows`` rows that a compiled writer fills (sitl_plant/_frame.py);
        :meth:`write_block` then writes its first rows as they are (no Python per row)."""
        self._block = np.zeros((n_rows, len(self.columns)))
        return self._block

    def write_block(self, n_rows: int) -> None:
        """Append the first ``n_rows`` rows of :meth:`row_block`'s block (flushed as
        :meth:`append`'s rows: whole rows, at least every ``flush_every_s`` once enough wait)."""
        self.append_array(self._block[:n_rows])

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_records(stem: Path) -> dict[str, NDArray[np.float64]]:
    """Read a record file back as {column: array}; a torn final row is dropped."""
    header = json.loads(Path(f"{stem}.json").read_text())
    cols = header["columns"]
    raw = Path(f"{stem}.f64").read_bytes()
    n = len(raw) // (8 * len(cols))
    arr = np.frombuffer(raw[: n * 8 * len(cols)], dtype="<f8").reshape(n, len(cols))
    return {c: arr[:, i].copy() for i, c in enumerate(cols)}


class RecordTail:
    """Incremental reader of a record file that another process is still writing.

    ``read_new()`` returns the whole rows appended since the last call (``{column: array}``,
    empty arrays when nothing new or the file does not exist yet), at most ``max_rows`` of
    them when given (the rest stay for the next call: :meth:`rows_waiting`); a row torn by a
    flush in progress is kept for the next call. A file that shrinks (a new run overwrote it)
    is read again from its start.
    """

    def __init__(self, stem: Path) -> None:
        self.stem = stem
        self.columns: tuple[str, ...] | None = None
        self.rows_read = 0
        self._offset = 0

    def _header(self) -> tuple[str, ...] | None:
        if self.columns is None:
            try:
                self.columns = tuple(json.loads(Path(f"{self.stem}.json").read_text())["columns"])
            except (OSError, ValueError, KeyError):
                return None  # not written yet (or half written)
        return self.columns

    def rows_waiting(self) -> int:
        """Whole rows on disk not read yet (0 before the file or its header exists)."""
        cols = self._header()
        if cols is None:
            return 0
        try:
            size = os.stat(f"{self.stem}.f64").st_size
        except OSError:
            return 0
        start = self._offset if size >= self._offset else 0  # truncated: read from the start
        return (size - start) // (8 * len(cols))

    def read_new(self, max_rows: int | None = None) -> dict[str, NDArray[np.float64]]:
        """Rows appended since the last call (at most ``max_rows``), as {column: float64
        array}."""
        cols = self._header()
        if cols is None:
            return {}
        row_bytes = 8 * len(cols)
        try:
            with open(f"{self.stem}.f64", "rb") as f:
                size = f.seek(0, 2)
                if size < self._offset:  # truncated: a new writer started over
                    self._offset = 0
                    self.rows_read = 0
                n = (size - self._offset) // row_bytes
                if max_rows is not None:
                    n = min(n, max(max_rows, 0))
                f.seek(self._offset)
                raw = f.read(n * row_bytes)
        except OSError:
            raw = b""
        n = len(raw) // row_bytes
        self._offset += n * row_bytes
        self.rows_read += n
        arr = np.frombuffer(raw[: n * row_bytes], dtype="<f8").reshape(n, len(cols))
        return {c: arr[:, i].copy() for i, c in enumerate(cols)}
