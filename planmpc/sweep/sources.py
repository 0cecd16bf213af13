"""What a sweep runs on: families (bundled or files) and problems (bundled names or files).

``SOURCE`` on the command line is, in this order: a bundled family's name, a
bundled problem's name, or a file, which is a family when it has a
``[course]`` table and a problem otherwise. Families give their scenarios
(``--scenarios A:B`` picks indices); problems are gathered into one group
called ``problems``.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from .tasks import ScenarioRef

#: The group name of problems given directly.
PROBLEMS_GROUP = "problems"


@dataclass(frozen=True)
class SweepScenario:
    """A scenario of a sweep: what the workers need, and what the summary reports of it.

    Attributes
    ----------
    ref : name, family, index, fingerprint and problem data
    params : what was drawn (JSON-ready; see docs/families.md)
    has_patch : whether the floor has friction patches (otherwise no bound is computed)
    """

    ref: ScenarioRef
    params: dict[str, Any]
    has_patch: bool

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.ref.name


@dataclass(frozen=True)
class SweepSource:
    """One group of scenarios: a family's, or the problems given directly."""

    name: str
    scenarios: tuple[SweepScenario, ...]


def parse_range(text: str, option: str) -> tuple[int, int]:
    """``A:B`` (B > A >= 0) as a pair of ints, or an InputError naming ``option``."""
    a, sep, b = text.partition(":")
    try:
        lo, hi = int(a), int(b)
    except ValueError:
        raise InputError(f"expected A:B with whole numbers A < B, got {text!r}", key=option) from None
    if not sep or lo < 0 or hi <= lo:
        raise InputError(f"expected A:B with whole numbers 0 <= A < B, got {text!r}", key=option)
    return lo, hi


def _scenario(sc: Any) -> SweepScenario:
    patches = sc.data.get("surface", {}).get("patches", [])
    ref = ScenarioRef(sc.name, sc.family, sc.index, sc.fingerprint, sc.data)
    return SweepScenario(ref, dict(sc.params), bool(patches))


def _is_family_file(path: Path) -> bool:
    from ..loader import read_toml

    return "course" in read_toml(path)


def resolve_sources(names: Sequence[str], scenarios: tuple[int, int] | None = None) -> list[SweepSource]:
    """The sweep's groups of scenarios, in the order given (problems gathered last, in their order).

    Parameters
    ----------
    names
        The SOURCE arguments.
    scenarios
        Indices [A, B) of every family's scenarios (default: all of them, ``count``).
    """
    from ..loader import bundled_problems
    from ..scenarios import bundled_families, load_family, scenario_from_problem

    families, problems = bundled_families(), bundled_problems()
    groups: list[SweepSource] = []
    direct: list[SweepScenario] = []
    seen: set[str] = set()
    for name in names:
        path = Path(name)
        if name in families or (path.is_file() and name not in problems and _is_family_file(path)):
            family = load_family(name)
            lo, hi = scenarios or (0, family.count)
            items = tuple(_scenario(family.scenario(i)) for i in range(lo, hi))
            if family.name in seen:
                raise InputError(f"family {family.name!r} given twice", file=name)
            seen.add(family.name)
            groups.append(SweepSource(family.name, items))
        elif name in problems or path.is_file():
            direct.append(_scenario(scenario_from_problem(name)))
        else:
            hint = difflib.get_close_matches(name, [*families, *problems], n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else (
                f" (bundled families: {', '.join(families)}; problems: {', '.join(problems)})"
            )
            raise InputError(f"no such file, bundled family or bundled problem{extra}", file=name)
    if direct:
        names_seen = [s.name for s in direct]
        dup = next((n for n in names_seen if names_seen.count(n) > 1), None)
        if dup is not None:
            raise InputError(f"problem {dup!r} given twice", file=dup)
        groups.append(SweepSource(PROBLEMS_GROUP, tuple(direct)))
    return groups
