"""A one-line notice before a model is compiled for the first time (``[compile] ...`` on stderr).

Compiling the plant takes about a second and the NMPC's linearisation about
8 s (gcc -O2, the project's 2-core machine); both are cached on disk
(:mod:`planmpc.dynamics.compile`), so this happens once per machine and
version. The notice says so before the wait, and is silenced with ``-q``.

It looks for a cached library of the function's name in the cache directory;
one built by another version still counts as cached here (so the notice may
be missing when a stale library is rebuilt; the compile itself is not
affected).
"""

from __future__ import annotations

import os
import shutil
from typing import Any

from ..progress import note

_ANNOUNCED: set[str] = set()


def will_compile(fun: Any) -> bool:
    """Whether :func:`~planmpc.dynamics.compile.compiled` is about to compile ``fun`` (nothing cached yet)."""
    if os.environ.get("PLANMPC_NO_COMPILE"):
        return False
    if not any(shutil.which(c) for c in (os.environ.get("CC"), "gcc", "cc") if c):
        return False
    from .compile import cache_dir

    try:
        directory = cache_dir()
    except OSError:
        return False
    name = fun.name()
    return not any(directory.glob(f"{name}-*.so"))


def announce_compile(fun: Any, what: str, seconds: float) -> None:
    """``[compile] compiling WHAT once, about SECONDS s (cached for later runs)`` if it is about to be compiled."""
    name = fun.name()
    if name in _ANNOUNCED or not will_compile(fun):
        return
    _ANNOUNCED.add(name)
    note("compile", f"compiling {what} once, about {seconds:.0f} s (cached for later runs)")
