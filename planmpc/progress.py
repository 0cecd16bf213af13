"""Progress and notices on standard error, silenced by ``planmpc -q``.

Long work reports what it is doing on stderr (standard output carries only
results, e.g. the ``--json`` object). The command line sets :data:`QUIET`
from ``-q/--quiet``; library users who want silence set it themselves or pass
their own ``progress`` callables to the functions that take one.
"""

from __future__ import annotations

import sys

#: When true, :func:`note` prints nothing (set by ``planmpc -q``).
QUIET = False


def note(tag: str, message: str) -> None:
    """Print ``[tag] message`` on stderr unless :data:`QUIET`."""
    if not QUIET:
        print(f"[{tag}] {message}", file=sys.stderr, flush=True)


def set_quiet(quiet: bool) -> None:
    """Silence (or restore) :func:`note`."""
    global QUIET
    QUIET = bool(quiet)
