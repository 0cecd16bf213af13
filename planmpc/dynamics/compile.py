"""Compile CasADi Functions to C once and keep the shared library in a cache.

The CasADi virtual machine evaluates the plant's period function in about
110 us; compiled with gcc -O2 it takes about 11 us (measured on the project's
2-core machine, 10 RK4 substeps). :func:`compiled` generates C code
(``casadi.CodeGenerator``), hashes it, and loads ``<cache>/<name>-<hash>.so``
with ``casadi.external``, compiling it first if it is not there (under a
second for the plant, about 10 s for the NMPC's linearisation).

- Cache directory: ``$PLANMPC_CACHE_DIR``, else ``$XDG_CACHE_HOME/planmpc``,
  else ``~/.cache/planmpc``; a temporary directory when none is writable.
- Compiler: ``$CC``, else ``gcc``, else ``cc``.
- ``PLANMPC_NO_COMPILE=1``, a missing compiler or a failed compilation fall
  back to the uncompiled Function (same results, slower), with one warning.
- Many processes may share the cache at once (sweep workers): every file is
  written under a temporary name and renamed into place, so a reader sees
  either no library or a whole one. Each library has a checksum file beside it
  (``<name>-<hash>.so.sha256``, written before the library is renamed into
  place); a library whose bytes do not match it (truncated, overwritten, or
  from a writer that died) is rebuilt, never loaded.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca

#: Compiler flags.
CFLAGS = ("-O2", "-shared", "-fPIC")
#: Suffix of the checksum file beside each library.
CHECKSUM_SUFFIX = ".sha256"

_LOADED: dict[str, Any] = {}


def _notify(message: str) -> None:
    from ..progress import note

    note("compile", message)


#: Called with a one-line message just before a function is compiled (None: silent; ``planmpc -q``
#: silences :func:`planmpc.progress.note`, which prints it by default).
on_compile: Callable[[str], None] | None = _notify


def cache_dir() -> Path:
    """The directory holding compiled functions (created if needed)."""
    candidates = []
    if os.environ.get("PLANMPC_CACHE_DIR"):
        candidates.append(Path(os.environ["PLANMPC_CACHE_DIR"]))
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    candidates.append(Path(base) / "planmpc")
    candidates.append(Path(tempfile.gettempdir()) / f"planmpc-cache-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    for directory in candidates:
        try:
            directory.mkdir(parents=True, exist_ok=True)
            if os.access(directory, os.W_OK):
                return directory
        except OSError:
            continue
    raise OSError("no writable cache directory")


def _compiler() -> str | None:
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name and shutil.which(name):
            return name
    return None


def _sha256(file: Path) -> str:
    return hashlib.sha256(file.read_bytes()).hexdigest()


def is_valid_library(library: Path) -> bool:
    """Whether ``library`` exists and its bytes match the checksum file beside it."""
    checksum = library.with_name(library.name + CHECKSUM_SUFFIX)
    try:
        return checksum.read_text(encoding="ascii").strip() == _sha256(library)
    except (OSError, UnicodeDecodeError):
        return False


def _write_atomically(target: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _build(compiler: str, source: Path, target: Path) -> None:
    """Compile ``source`` into ``target`` (and its checksum), both renamed into place."""
    partial = source.with_suffix(".so")
    subprocess.run(
        [compiler, *CFLAGS, "-o", str(partial), str(source), "-lm"], check=True, capture_output=True, timeout=300
    )
    _write_atomically(target.with_name(target.name + CHECKSUM_SUFFIX), (_sha256(partial) + "\n").encode("ascii"))
    os.replace(partial, target)


def compiled(fun: Any, what: str | None = None, seconds: float | None = None) -> Any:
    """``fun`` compiled to a shared library and loaded, or ``fun`` itself when compiling is not possible.

    Loaded libraries are kept per process by function name (names must identify the function).
    ``what`` and ``seconds`` word the notice given just before a compilation
    ("compiling the NMPC once, about 10 s (cached for later runs)").
    """
    if os.environ.get("PLANMPC_NO_COMPILE"):
        return fun
    if fun.name() in _LOADED:
        return _LOADED[fun.name()]
    compiler = _compiler()
    if compiler is None:
        warnings.warn("no C compiler found: the plant and the NMPC run uncompiled (about 10x slower)", RuntimeWarning, stacklevel=2)
        return fun
    name = fun.name()
    try:
        directory = cache_dir()
        with tempfile.TemporaryDirectory(dir=directory) as tmp:
            gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            gen.add(fun)
            gen.generate(tmp + os.sep)
            source_file = Path(tmp, f"{name}.c")
            source = source_file.read_bytes()
            digest = hashlib.sha256(source + str(ca.__version__).encode() + " ".join(CFLAGS).encode()).hexdigest()[:16]
            target = directory / f"{name}-{digest}.so"
            if not is_valid_library(target):
                if on_compile is not None:
                    about = f", about {seconds:.0f} s" if seconds else ""
                    on_compile(f"compiling {what or name} once{about} (cached for later runs in {directory})")
                _build(compiler, source_file, target)
        loaded = ca.external(name, str(target))
        _LOADED[name] = loaded
        return loaded
    except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
        warnings.warn(f"compiling {name} failed ({exc}): it runs uncompiled (slower)", RuntimeWarning, stacklevel=2)
        return fun
