"""What a family draws, counted over its scenarios: courses, placements, loads, speeds, re-draws.

``python -m planmpc.scenarios.census FAMILY [N]`` prints the counts over
scenarios 0 .. N - 1 (default: the family's count) as JSON; the bundled
families' table in docs/families.md comes from it.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from collections.abc import Iterable
from typing import Any

from .family import Family, load_family


def census(family: Family, indices: Iterable[int] | None = None) -> dict[str, Any]:
    """Counts over scenarios ``indices`` (default 0 .. count - 1) of ``family``.

    Returns
    -------
    dict
        ``scenarios``; ``courses`` (per kind); ``length`` ([min, max], m);
        ``patches`` (per ``where``); ``loads`` (per ``at``); ``loads_taken_off``;
        ``moving_ends`` (scenarios with a non-zero start or end speed);
        ``redrawn`` (scenarios not given by their first draw).
    """
    chosen = list(range(family.count) if indices is None else indices)
    kinds: Counter[str] = Counter()
    where: Counter[str] = Counter()
    at: Counter[str] = Counter()
    lengths: list[float] = []
    off = moving = redrawn = 0
    for i in chosen:
        params = family.scenario(i).params
        kinds[params["course"]["kind"]] += 1
        lengths.append(params["course"]["length"])
        where.update(p["where"] for p in params["patches"])
        at.update(ld["at"] for ld in params["loads"])
        off += sum(ld["until_s"] is not None for ld in params["loads"])
        moving += params["v_start"] > 0 or params["v_end"] > 0
        redrawn += params["attempt"] > 0
    return {
        "family": family.name,
        "scenarios": len(chosen),
        "courses": dict(sorted(kinds.items())),
        "length": [min(lengths), max(lengths)] if lengths else None,
        "patches": dict(sorted(where.items())),
        "loads": dict(sorted(at.items())),
        "loads_taken_off": off,
        "moving_ends": moving,
        "redrawn": redrawn,
    }


def main(argv: list[str] | None = None) -> int:
    """Print the census of a family as JSON."""
    args = sys.argv[1:] if argv is None else argv
    if not 1 <= len(args) <= 2:
        print("usage: python -m planmpc.scenarios.census FAMILY [N]", file=sys.stderr)
        return 2
    family = load_family(args[0])
    n = int(args[1]) if len(args) == 2 else family.count
    print(json.dumps(census(family, range(n))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
