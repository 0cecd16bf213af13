"""Exceptions shared by the whole package.

Malformed input is an :class:`InputError` (a ``ValueError``): it names the file,
the key and what was expected against what was found, in one line. A
well-formed problem that cannot be solved is *not* an exception: solvers return
a result with a status (see the planners), and the CLI maps it to exit status 3.
"""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Malformed input: a file, a key, and what is wrong with it.

    Parameters
    ----------
    message
        What is wrong, ideally "expected X, got Y".
    file
        The file the value came from, if any.
    key
        The dotted key path, e.g. ``path.sections[2].radius``.
    """

    def __init__(self, message: str, *, file: str | Path | None = None, key: str | None = None) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.key = key
        super().__init__(self.__str__())

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.key) if p]
        return ": ".join([*parts, self.message]).replace("\n", " ")

    def located(self, file: str | Path | None = None, key_prefix: str | None = None) -> InputError:
        """Return a copy with the file set (if unset) and the key prefixed."""
        key = self.key
        if key_prefix:
            key = key_prefix if not key else f"{key_prefix}.{key}"
        return InputError(self.message, file=self.file or (None if file is None else str(file)), key=key)
