"""Named layouts of flat vectors: the NMPC's parameters, laid out once and used by name on both sides.

A :class:`Layout` is an ordered list of (name, size). The OCP splits its
symbolic parameter vector with :meth:`Layout.split`; the controller fills the
numeric vector with :meth:`Layout.pack`. Neither writes an offset by hand.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Layout:
    """An ordered list of named blocks of a flat vector.

    Attributes
    ----------
    fields : (name, size) in order
    """

    fields: tuple[tuple[str, int], ...]

    @property
    def size(self) -> int:
        """Length of the whole vector."""
        return sum(n for _, n in self.fields)

    def slices(self) -> dict[str, slice]:
        """name -> slice of the vector."""
        out, start = {}, 0
        for name, n in self.fields:
            out[name] = slice(start, start + n)
            start += n
        return out

    def split(self, vector: Any) -> dict[str, Any]:
        """The blocks of ``vector`` (numpy or CasADi) by name."""
        return {name: vector[sl] for name, sl in self.slices().items()}

    def pack(self, values: Mapping[str, ArrayLike], out: FloatArray | None = None) -> FloatArray:
        """The flat vector of ``values`` (every name, each broadcast to its size), written into ``out`` if given.

        Raises
        ------
        KeyError
            For a missing or unknown name.
        ValueError
            For a block of the wrong size.
        """
        unknown = set(values) - {name for name, _ in self.fields}
        if unknown:
            raise KeyError(f"unknown parameter blocks: {', '.join(sorted(unknown))}")
        vec = np.empty(self.size) if out is None else out
        for name, sl in self.slices().items():
            block = np.asarray(values[name], dtype=float).ravel()
            size = sl.stop - sl.start
            if block.size == 1 and size != 1:
                block = np.full(size, float(block[0]))
            if block.size != size:
                raise ValueError(f"parameter block {name!r}: expected {size} values, got {block.size}")
            vec[sl] = block
        return vec
