"""Compile CasADi Functions to C once and keep the shared library in a cache.

The CasADi virtual machine evaluates the plant's period function in about
110 us; compiled with gcc -O2 it takes about 11 us (measured on the project's
2-core machine, 10 RK4 substeps). :func:`compiled` generates C code
(``casadi.CodeGenerator``), and loads the library :func:`planmpc.native.cached_library`
builds from it (hashed, checksummed, shared safely by many processes; the
cache directory and the compiler are chosen there) with ``casadi.external``
(under a second to compile for the plant, about 10 s for the NMPC's
linearisation).

``PLANMPC_NO_COMPILE=1``, a missing compiler or a failed compilation fall
back to the uncompiled Function (same results, slower), with one warning.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca

from ..native import CFLAGS, CHECKSUM_SUFFIX, cache_dir, cached_library, compiling_disabled, is_valid_library  # noqa: F401 - re-exported
from ..native import find_compiler as _compiler

_LOADED: dict[str, Any] = {}


def _notify(message: str) -> None:
    from ..progress import note

    note("compile", message)


#: Called with a one-line message just before a function is compiled (None: silent; ``planmpc -q``
#: silences :func:`planmpc.progress.note`, which prints it by default).
on_compile: Callable[[str], None] | None = _notify


def compiled(fun: Any, what: str | None = None, seconds: float | None = None) -> Any:
    """``fun`` compiled to a shared library and loaded, or ``fun`` itself when compiling is not possible.

    Loaded libraries are kept per process by function name (names must identify the function).
    ``what`` and ``seconds`` word the notice given just before a compilation
    ("compiling the NMPC once, about 10 s (cached for later runs)").
    """
    if compiling_disabled():
        return fun
    if fun.name() in _LOADED:
        return _LOADED[fun.name()]
    compiler = _compiler()
    if compiler is None:
        warnings.warn("no C compiler found: the plant and the NMPC run uncompiled (about 10x slower)", RuntimeWarning, stacklevel=2)
        return fun
    name = fun.name()

    def announce(directory: Path) -> None:
        if on_compile is not None:
            about = f", about {seconds:.0f} s" if seconds else ""
            on_compile(f"compiling {what or name} once{about} (cached for later runs in {directory})")

    try:
        with tempfile.TemporaryDirectory(dir=cache_dir()) as tmp:
            gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            gen.add(fun)
            gen.generate(tmp + os.sep)
            source = Path(tmp, f"{name}.c").read_bytes()
        target = cached_library(name, source, compiler, str(ca.__version__), announce)
        loaded = ca.external(name, str(target))
        _LOADED[name] = loaded
        return loaded
    except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
        warnings.warn(f"compiling {name} failed ({exc}): it runs uncompiled (slower)", RuntimeWarning, stacklevel=2)
        return fun
