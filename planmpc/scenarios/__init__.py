"""Scenario families: seeded problems drawn from a family file, for robustness sweeps.

- :func:`load_family` / :func:`parse_family` read a family file (docs/families.md)
  into a :class:`Family`; :func:`bundled_families` lists the bundled ones;
- :meth:`Family.scenario` draws scenario ``index``: a :class:`Scenario`
  holding the problem file's data, what was drawn (``params``), a
  fingerprint and the validated problem;
- :func:`scenario_from_problem` makes a problem file a scenario of the
  pseudo-family "problems";
- :func:`emit` writes scenarios as ordinary problem files.
"""

from .emit import emit, write_scenario
from .family import Family, bundled_families, load_family, parse_family
from .scenario import Scenario, fingerprint, scenario_from_problem

__all__ = [
    "Family",
    "Scenario",
    "bundled_families",
    "emit",
    "fingerprint",
    "load_family",
    "parse_family",
    "scenario_from_problem",
    "write_scenario",
]
