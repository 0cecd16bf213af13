"""A small TOML writer: enough for problem files, exact for what it supports.

:func:`dumps` writes a ``dict`` as TOML 1.0 text that ``tomllib.loads`` reads
back equal: tables (``[a.b]``), arrays of tables (``[[a.b]]``), strings
(basic strings, escaped), integers, floats (``repr``, so every float round
trips exactly; ``inf``/``-inf``/``nan`` as TOML spells them), booleans and
arrays (nested arrays; a table inside an array that is not an array of tables
becomes an inline table). Dates and times are not supported.

Layout: the scalars and arrays of a table come first, then its sub-tables,
then its arrays of tables, so the text reads like a hand-written problem file.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def dumps(data: Mapping[str, Any]) -> str:
    """TOML text of ``data`` (a mapping with string keys).

    Raises
    ------
    TypeError
        For a value of a type TOML cannot hold here (None, dates, other objects)
        or a non-string key.
    """
    lines: list[str] = []
    _table(data, (), lines, header=None)
    while lines and lines[0] == "":
        lines.pop(0)
    return "\n".join(lines) + "\n" if lines else ""


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and len(value) > 0 and all(isinstance(v, Mapping) for v in value)


def _table(data: Mapping[str, Any], path: tuple[str, ...], lines: list[str], header: str | None) -> None:
    if header is not None:
        lines += ["", header]
    plain = [(k, v) for k, v in data.items() if not isinstance(v, Mapping) and not _is_table_array(v)]
    tables = [(k, v) for k, v in data.items() if isinstance(v, Mapping)]
    arrays = [(k, v) for k, v in data.items() if _is_table_array(v)]
    for key, value in plain:
        lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in tables:
        sub = (*path, key)
        # A table with only sub-tables still gets its header, so an empty table survives.
        _table(value, sub, lines, header=f"[{_dotted(sub)}]")
    for key, items in arrays:
        sub = (*path, key)
        for item in items:
            _table(item, sub, lines, header=f"[[{_dotted(sub)}]]")


def _dotted(path: tuple[str, ...]) -> str:
    return ".".join(_key(k) for k in path)


def _key(key: Any) -> str:
    if not isinstance(key, str):
        raise TypeError(f"TOML keys are strings, got {type(key).__name__} {key!r}")
    return key if _BARE_KEY.match(key) else _string(key)


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = repr(x)
    # repr gives "1e+16" / "5e-324" (valid TOML) or "1.5" (valid); never a bare integer.
    return text


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as TOML")
