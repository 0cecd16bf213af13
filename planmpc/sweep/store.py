"""A sweep's output directory: append-only JSON lines that survive interruption, and resumption.

Layout of ``DIR``:

- ``results.jsonl``: one JSON object per finished run, appended as it
  finishes (the format of docs/cli.md);
- ``bounds.jsonl``: one JSON object per solved bound (a scenario and the
  entry state it was solved from; a cache, so that a resumed sweep does not
  solve it again);
- ``tracks/<scenario>/<controller>-s<seed>.npy``: the run's decimated track
  (for the figures), written before the run's line;
- ``.lock``: held (``flock``) while a sweep writes, so two sweeps never write
  one directory at once.

Each line is written with one ``write`` call on a file opened for appending
and flushed to disk at once, so a killed sweep leaves whole lines and at most
one partial last line; :class:`SweepStore` cuts such a partial line off when
it opens the file again (its run is then run again). A run is identified by
its scenario's name and fingerprint (a changed family file changes the
fingerprint, so stale results are not reused), the controller and the seed;
a key already present is never written again.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

RESULTS, BOUNDS, TRACKS, LOCK = "results.jsonl", "bounds.jsonl", "tracks", ".lock"

RunKey = tuple[str, str, str, int]


def run_key(record: dict[str, Any]) -> RunKey:
    """The key of a results line."""
    return (record["problem"], record["fingerprint"], record["controller"], int(record["seed"]))


def track_file(directory: Path, key: RunKey) -> Path:
    """Where a run's track lives in a sweep directory."""
    name, _, controller, seed = key
    return directory / TRACKS / name / f"{controller}-s{seed}.npy"


class JsonLines:
    """An append-only file of JSON objects, one per line, repaired on open.

    Parameters
    ----------
    file
        The file (created if missing).
    """

    def __init__(self, file: Path) -> None:
        self.file = file
        self.records = list(self._read())
        self._fd = os.open(file, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def _read(self) -> Iterator[dict[str, Any]]:
        if not self.file.exists():
            return
        data = self.file.read_bytes()
        whole = data.rfind(b"\n") + 1
        if whole < len(data):  # a line cut by an interruption: drop it, its run is run again
            with self.file.open("r+b") as fh:
                fh.truncate(whole)
        for number, line in enumerate(data[:whole].splitlines(), start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except ValueError:
                raise InputError(f"line {number} is not JSON; move the file away to start afresh", file=self.file) from None
            if not isinstance(record, dict):
                raise InputError(f"line {number} is not a JSON object", file=self.file)
            yield record

    def append(self, record: dict[str, Any]) -> None:
        """Write one record as one whole line, on disk before this returns."""
        line = (json.dumps(record, allow_nan=False, separators=(",", ":")) + "\n").encode("utf-8")
        written = os.write(self._fd, line)
        if written != len(line):  # a regular file takes the whole buffer; anything else is a disk problem
            raise OSError(f"{self.file}: short write ({written} of {len(line)} bytes)")
        os.fsync(self._fd)
        self.records.append(record)

    def close(self) -> None:
        """Close the file."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class SweepStore:
    """The output directory of a sweep, locked for writing while open.

    Raises
    ------
    InputError
        When the directory cannot be created, another sweep holds its lock, or a
        line of its files is corrupt.
    """

    def __init__(self, directory: str | Path) -> None:
        from ..files import ensure_directory

        self.directory = ensure_directory(directory)
        self._lock = os.open(self.directory / LOCK, os.O_WRONLY | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._lock)
            raise InputError("another sweep is writing this directory (its .lock is held)", file=self.directory) from None
        self.results = JsonLines(self.directory / RESULTS)
        self.bounds = JsonLines(self.directory / BOUNDS)
        self._runs: dict[RunKey, dict[str, Any]] = {}
        for record in self.results.records:
            self._runs.setdefault(run_key(record), record)
        self._bounds: set[tuple[str, tuple[float, ...]]] = {
            (b["fingerprint"], tuple(b["entry_key"])) for b in self.bounds.records
        }

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the files and release the lock."""
        self.results.close()
        self.bounds.close()
        if self._lock >= 0:
            os.close(self._lock)  # closing the descriptor releases the flock
            self._lock = -1

    # -- runs --------------------------------------------------------------
    def has_run(self, key: RunKey) -> bool:
        """Whether the run is in the results."""
        return key in self._runs

    def run(self, key: RunKey) -> dict[str, Any] | None:
        """The results line of a run, or None."""
        return self._runs.get(key)

    def add_run(self, record: dict[str, Any], track: np.ndarray | None = None) -> bool:
        """Append a finished run (its track first); False, and nothing written, when it is already there."""
        key = run_key(record)
        if key in self._runs:
            return False
        if track is not None:
            self.write_track(key, track)
        self.results.append(record)
        self._runs[key] = record
        return True

    # -- tracks ------------------------------------------------------------
    def track_file(self, key: RunKey) -> Path:
        """Where a run's track lives."""
        return track_file(self.directory, key)

    def write_track(self, key: RunKey, track: np.ndarray) -> None:
        """Write a track atomically (temporary name, then rename)."""
        file = self.track_file(key)
        file.parent.mkdir(parents=True, exist_ok=True)
        tmp = file.with_name(f".{file.name}.{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            np.save(fh, track)
        os.replace(tmp, file)

    @staticmethod
    def read_track(directory: Path, key: RunKey) -> np.ndarray | None:
        """A run's track, shape (K, 2), or None when it is not there (no lock needed: files are renamed in whole)."""
        try:
            return np.load(track_file(directory, key))
        except (OSError, ValueError):
            return None

    # -- bounds ------------------------------------------------------------
    def add_bound(self, record: dict[str, Any]) -> None:
        """Cache a solved bound (keyed by scenario fingerprint and entry state)."""
        key = (record["fingerprint"], tuple(record["entry_key"]))
        if key not in self._bounds:
            self.bounds.append(record)
            self._bounds.add(key)
