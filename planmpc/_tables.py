"""Typed, validated access to parsed TOML tables.

A :class:`TableReader` wraps one TOML table. Each getter coerces and checks a
value and raises :class:`~planmpc.errors.InputError` naming the file, the full
key path and "expected ..., got ...". Every key read is remembered, so
:meth:`TableReader.finish` can reject the keys nobody asked for, with a
did-you-mean hint.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .errors import InputError
from .ranges import MAX_FILE_BYTES, Range, range_of

_MISSING = object()


def _describe(value: Any) -> str:
    """Short human description of a parsed TOML value for error messages."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)} items"
    return type(value).__name__


def read_toml_file(path: str | Path, limit: int = MAX_FILE_BYTES) -> dict[str, Any]:
    """Parse a TOML file; every failure is an :class:`InputError` naming the file.

    The file must be a regular file of at most ``limit`` bytes (so that
    ``/dev/zero``, a FIFO or a huge file is refused before it is read), in
    UTF-8, and nest arrays and tables no deeper than the parser's recursion
    allows.
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError("no such file", file=path) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=path) from None
    except ValueError:  # an embedded NUL byte
        raise InputError("expected a file name, got one with a NUL character", file=repr(str(path))) from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError("expected a TOML file, got a directory", file=path)
    if not stat.S_ISREG(info.st_mode):
        raise InputError("expected a regular TOML file, got a device, pipe or socket", file=path)
    if info.st_size > limit:
        raise InputError(f"expected a file of at most {limit // 2**20} MiB, got {info.st_size / 2**20:.1f} MiB", file=path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=path) from None
    if len(raw) > limit:
        raise InputError(f"expected a file of at most {limit // 2**20} MiB, got more", file=path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"expected UTF-8 text, got byte {raw[exc.start]:#04x} at offset {exc.start}", file=path) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"TOML syntax error: {exc}", file=path) from None
    except RecursionError:
        raise InputError("expected arrays and tables nested a few levels deep, got nesting too deep to parse", file=path) from None


def _generic(key: str) -> str:
    """``key`` with every index ``[i]`` written ``[]``."""
    out, depth = [], 0
    for ch in key:
        if ch == "[":
            depth += 1
            if depth == 1:
                out.append("[]")
        elif ch == "]":
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def _range(key: str) -> Range | None:
    try:
        return range_of(key)
    except KeyError:
        return None


class TableReader:
    """Read keys from one TOML table with validation and unknown-key checks.

    Parameters
    ----------
    table
        The parsed table.
    file
        Source file, for messages.
    prefix
        Dotted key path of this table ("" for the document root).
    schema
        Optional: the keys each table may hold, by generic key path (``[]``
        for any index, "" for the root). A table whose path is in it has its
        unknown keys reported as soon as it is read, before any missing or
        malformed value; its sub-tables inherit the schema.
    """

    def __init__(
        self,
        table: dict[str, Any],
        file: str | Path | None,
        prefix: str = "",
        schema: dict[str, tuple[str, ...]] | None = None,
    ) -> None:
        self._table = table
        self.file = file
        self.prefix = prefix
        self._seen: set[str] = set()
        self._schema = schema
        allowed = None if schema is None else schema.get(_generic(prefix))
        if allowed is not None:
            for name in table:
                if name not in allowed:
                    raise self._unknown(name, sorted(allowed))

    # -- helpers -----------------------------------------------------------
    def key(self, name: str) -> str:
        """Full dotted key path of ``name`` in this table."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str | None, message: str) -> InputError:
        """An :class:`InputError` located at key ``name`` of this table."""
        return InputError(message, file=self.file, key=self.key(name) if name else (self.prefix or None))

    def has(self, name: str) -> bool:
        """Whether the key is present (does not mark it as read)."""
        return name in self._table

    def _get(self, name: str, default: Any) -> Any:
        self._seen.add(name)
        if name in self._table:
            return self._table[name]
        if default is _MISSING:
            # A misspelt required key reads better as the misspelling than as "missing".
            typo = difflib.get_close_matches(name, [k for k in self._table if k not in self._seen], n=1, cutoff=0.6)
            if typo:
                raise self.error(typo[0], f"unknown key (did you mean {name!r}?)")
            raise self.error(name, "missing required key")
        return default

    # -- scalars -----------------------------------------------------------
    def number(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        minimum: float | None = None,
        maximum: float | None = None,
        exclusive_minimum: float | None = None,
        exclusive_maximum: float | None = None,
    ) -> float:
        """A finite number (int or float; booleans are rejected)."""
        value = self._get(name, default)
        if value is default and default is not _MISSING:
            return value
        return check_number(
            value,
            lambda msg: self.error(name, msg),
            positive=positive,
            nonnegative=nonnegative,
            minimum=minimum,
            maximum=maximum,
            exclusive_minimum=exclusive_minimum,
            exclusive_maximum=exclusive_maximum,
            within=_range(self.key(name)),
        )

    def string(self, name: str, default: Any = _MISSING, *, choices: Sequence[str] | None = None) -> str:
        """A string, optionally one of ``choices``."""
        value = self._get(name, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {_describe(value)}")
        if choices is not None and value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise self.error(name, f"expected one of {', '.join(map(repr, choices))}, got {value!r}{extra}")
        return value

    def vector(self, name: str, length: int, default: Any = _MISSING) -> tuple[float, ...]:
        """An array of exactly ``length`` finite numbers."""
        value = self._get(name, default)
        if value is default and default is not _MISSING:
            return value
        return check_vector(value, length, lambda msg: self.error(name, msg), within=_range(self.key(name)))

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        """The value as parsed, for keys with several accepted forms."""
        return self._get(name, default)

    # -- nested tables -----------------------------------------------------
    def table(self, name: str, *, required: bool = False) -> TableReader | None:
        """A sub-table, or None when absent and not required."""
        value = self._get(name, _MISSING if required else None)
        if value is None:
            return None
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table, got {_describe(value)}")
        return TableReader(value, self.file, self.key(name), self._schema)

    def tables(self, name: str) -> list[TableReader]:
        """An array of tables (``[[name]]``); empty when absent."""
        value = self._get(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, f"expected an array of tables, got {_describe(value)}")
        return [TableReader(v, self.file, f"{self.key(name)}[{i}]", self._schema) for i, v in enumerate(value)]

    def _unknown(self, name: str, known: list[str]) -> InputError:
        hint = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        expected = f"; expected one of {', '.join(known)}" if known and not hint else ""
        return self.error(name, f"unknown key{extra}{expected}")

    def finish(self) -> None:
        """Reject every key of this table that no getter asked for."""
        known = sorted(self._seen)
        for name in self._table:
            if name not in self._seen:
                raise self._unknown(name, known)


def check_number(
    value: Any,
    fail: Any,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: float | None = None,
    exclusive_maximum: float | None = None,
    within: Range | None = None,
) -> float:
    """Validate one number; ``fail(message)`` builds the exception to raise.

    ``within`` is the documented range (:mod:`planmpc.ranges`), checked last.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail(f"expected a number, got {_describe(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise fail(f"expected a finite number, got {_describe(x)}")
    if positive and not x > 0:
        raise fail(f"expected a positive number, got {_describe(value)}")
    if nonnegative and x < 0:
        raise fail(f"expected a number >= 0, got {_describe(value)}")
    if minimum is not None and x < minimum:
        raise fail(f"expected a number >= {minimum:g}, got {_describe(value)}")
    if maximum is not None and x > maximum:
        raise fail(f"expected a number <= {maximum:g}, got {_describe(value)}")
    if exclusive_minimum is not None and not x > exclusive_minimum:
        raise fail(f"expected a number > {exclusive_minimum:g}, got {_describe(value)}")
    if exclusive_maximum is not None and not x < exclusive_maximum:
        raise fail(f"expected a number < {exclusive_maximum:g}, got {_describe(value)}")
    if within is not None and not within.contains(x):
        raise fail(f"expected a number {within.describe()}, got {_describe(value)}")
    return x


def check_vector(value: Any, length: int, fail: Any, within: Range | None = None) -> tuple[float, ...]:
    """Validate an array of ``length`` finite numbers (each in ``within``, when given)."""
    if not isinstance(value, list) or len(value) != length:
        raise fail(f"expected an array of {length} numbers, got {_describe(value)}")
    return tuple(check_number(v, lambda msg, i=i: fail(f"item {i}: {msg}"), within=within) for i, v in enumerate(value))
