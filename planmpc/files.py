"""Output files: early checks, so that bad output paths fail as bad input before any work; atomic writes.

Every file planmpc writes is written under a temporary name in its target
directory and renamed over the target when complete (:func:`atomic_path`),
so an interrupted run leaves the old file or none, never a truncated one
that looks whole. A directory of outputs (the experiment's) is staged in a
temporary sibling directory and swapped in when every file is written
(:func:`staged_directory`), so an interrupted run never mixes new figures
with an old run's metrics.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from .errors import InputError

#: Figure formats ``--plot`` writes, by file suffix.
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def check_writable(file: str | Path, *, key: str | None = None) -> Path:
    """``file`` as a Path, or an :class:`InputError` when it cannot be written there.

    The directory must exist and take a new file (tried with a temporary
    file, so a read-only file system fails here and not after the work).
    """
    file = Path(file)
    if not file.name:
        raise InputError("cannot write: expected a file name, got a directory", file=file, key=key)
    if not file.parent.exists():
        raise InputError(f"cannot write: directory {file.parent} does not exist", file=file, key=key)
    if file.is_dir():
        raise InputError("cannot write: is a directory", file=file, key=key)
    try:
        with tempfile.NamedTemporaryFile(dir=file.parent, prefix=f".{file.name}.", suffix=".probe"):
            pass
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror}", file=file, key=key) from None
    return file


def check_figure_file(file: str | Path, *, key: str = "--plot") -> Path:
    """A writable figure file whose suffix names a format planmpc writes (:data:`FIGURE_SUFFIXES`)."""
    path = Path(file)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        got = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
        raise InputError(
            f"expected a file name ending in {', '.join(FIGURE_SUFFIXES[:-1])} or {FIGURE_SUFFIXES[-1]} "
            f"(the format), got {got}",
            file=path,
            key=key,
        )
    return check_writable(path, key=key)


@contextlib.contextmanager
def atomic_path(file: str | Path) -> Iterator[Path]:
    """A temporary path next to ``file``; renamed to ``file`` when the block ends without an exception.

    On an exception (or an interrupt) the temporary file is removed and
    ``file`` keeps what it held before.
    """
    file = Path(file)
    fd, tmp = tempfile.mkstemp(dir=file.parent, prefix=f".{file.name}.", suffix=".part")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, file)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(file: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """``open`` on a temporary name next to ``file``, renamed to ``file`` once closed without an exception."""
    with atomic_path(file) as tmp:
        with open(tmp, mode, **kwargs) as fh:
            yield fh


def write_text_atomic(file: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``file`` atomically."""
    with atomic_open(file, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(file)


def ensure_directory(directory: str | Path) -> Path:
    """``directory``, created with its parents if missing, or an :class:`InputError` when it cannot be.

    For outputs that grow file by file (a sweep's results, emitted scenarios), unlike
    :func:`staged_directory`'s, which replace a directory whole.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError("cannot write: not a directory", file=directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the directory: {exc.strerror}", file=directory) from None
    if not os.access(directory, os.W_OK):
        raise InputError("cannot write: the directory is not writable", file=directory)
    return directory


def check_output_dir(directory: str | Path, own_files: Iterable[str] = ()) -> Path:
    """Fail as bad input unless ``directory`` can be (re)written by :func:`staged_directory`.

    It must be a directory or not exist; its parent must exist or be
    creatable and take a new directory (tried); and when it exists it may
    hold only ``own_files`` (the files a previous run wrote), since the swap
    replaces it whole.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError("cannot write: not a directory", file=directory)
    resolved = directory.resolve()
    if resolved == Path.cwd().resolve() or resolved in Path.cwd().resolve().parents:
        raise InputError("expected an output directory other than the current one or one above it (it is replaced whole)", file=directory)
    parent = directory.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(dir=parent, prefix=f".{directory.name}.", suffix=".probe")
        os.rmdir(probe)
    except OSError as exc:
        raise InputError(f"cannot write the directory: {exc.strerror}", file=directory) from None
    own = set(own_files)
    if own and directory.is_dir():
        foreign = sorted(p.name for p in directory.iterdir() if p.name not in own)
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise InputError(
                f"expected a new directory or one holding only a previous run's files, got other files ({shown}); "
                "choose another --out",
                file=directory,
            )
    return directory


@contextlib.contextmanager
def staged_directory(directory: str | Path, own_files: Iterable[str] = ()) -> Iterator[Path]:
    """A temporary directory next to ``directory``, swapped in for it when the block ends without an exception.

    The swap renames the old directory aside, renames the new one into
    place and removes the old one: at every moment ``directory`` is either
    the old run's complete output, the new run's, or (between the two
    renames) absent. On an exception the temporary directory is removed and
    ``directory`` is left as it was.
    """
    directory = check_output_dir(directory, own_files)
    parent = directory.absolute().parent
    stage = Path(tempfile.mkdtemp(dir=parent, prefix=f".{directory.name}.", suffix=".part"))
    try:
        yield stage
        os.chmod(stage, 0o755)
        old = None
        if directory.exists():
            old = Path(tempfile.mkdtemp(dir=parent, prefix=f".{directory.name}.", suffix=".old"))
            os.rmdir(old)
            os.replace(directory, old)
        os.replace(stage, directory)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
