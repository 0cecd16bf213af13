"""Build C source into a shared library once and keep it in a cache (no CasADi, no numpy).

Used by :mod:`planmpc.dynamics.compile` (CasADi-generated code: the plant,
the NMPC) and :mod:`planmpc.planning.passes_c` (the planner's hand-written
passes, loaded with ctypes; ``plan`` imports this module, so it imports
nothing heavy).

- Cache directory: ``$PLANMPC_CACHE_DIR``, else ``$XDG_CACHE_HOME/planmpc``,
  else ``~/.cache/planmpc``; a temporary directory when none is writable.
- Compiler: ``$CC``, else ``gcc``, else ``cc``.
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
from collections.abc import Callable, Sequence
from pathlib import Path

#: Compiler flags (the CasADi-generated code's: large files, where -O3 costs compile time for little).
CFLAGS = ("-O2", "-shared", "-fPIC")
#: Suffix of the checksum file beside each library.
CHECKSUM_SUFFIX = ".sha256"


def cache_dir() -> Path:
    """The directory holding compiled libraries (created if needed)."""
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


def find_compiler() -> str | None:
    """The C compiler to use (``$CC``, ``gcc``, ``cc``), or None when there is none."""
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name and shutil.which(name):
            return name
    return None


def compiling_disabled() -> bool:
    """Whether ``PLANMPC_NO_COMPILE`` asks for the uncompiled code."""
    return bool(os.environ.get("PLANMPC_NO_COMPILE"))


def _sha256(file: Path) -> str:
    return hashlib.sha256(file.read_bytes()).hexdigest()


def is_valid_library(library: Path) -> bool:
    """Whether ``library`` exists and its bytes match the checksum file beside it."""
    checksum = library.with_name(library.name + CHECKSUM_SUFFIX)
    try:
        return checksum.read_text(encoding="ascii").strip() == _sha256(library)
    except (OSError, UnicodeDecodeError):
        return False


def write_atomically(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` under a temporary name, then rename it into place."""
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def build(compiler: str, source: Path, target: Path, flags: Sequence[str] = CFLAGS) -> None:
    """Compile ``source`` into ``target`` (and its checksum) with ``flags``, both renamed into place."""
    partial = source.with_suffix(".so")
    subprocess.run([compiler, *flags, "-o", str(partial), str(source), "-lm"], check=True, capture_output=True, timeout=300)
    write_atomically(target.with_name(target.name + CHECKSUM_SUFFIX), (_sha256(partial) + "\n").encode("ascii"))
    os.replace(partial, target)


def cached_library(
    name: str,
    source: bytes,
    compiler: str,
    salt: str = "",
    announce: Callable[[Path], None] | None = None,
    flags: Sequence[str] = CFLAGS,
) -> Path:
    """The library built from C ``source``: ``<cache>/<name>-<hash>.so``, compiled first if not valid there.

    The hash covers the source, the ``flags`` and ``salt`` (e.g. the code generator's
    version). ``announce(directory)`` is called just before a compilation.
    Raises OSError or subprocess.SubprocessError when the build fails.
    """
    directory = cache_dir()
    digest = hashlib.sha256(source + salt.encode() + " ".join(flags).encode()).hexdigest()[:16]
    target = directory / f"{name}-{digest}.so"
    if not is_valid_library(target):
        if announce is not None:
            announce(directory)
        with tempfile.TemporaryDirectory(dir=directory) as tmp:
            source_file = Path(tmp, f"{name}.c")
            source_file.write_bytes(source)
            build(compiler, source_file, target, flags)
    return target
