"""Writing scenarios as ordinary problem files.

Each file is ``<directory>/<scenario name>.toml``: a comment header naming the
family, the index and the fingerprint, then the scenario's data as TOML
(:func:`planmpc.toml_write.dumps`, floats exact). It is written under a
temporary name and renamed, so a reader never sees half a file. Loading it
with :func:`planmpc.loader.load_problem` gives a problem equal to
``scenario.problem``.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from ..files import ensure_directory
from ..toml_write import dumps
from .family import Family
from .scenario import Scenario


def scenario_text(scenario: Scenario) -> str:
    """The problem file of ``scenario``: header comments and the TOML of its data."""
    origin = f"family {scenario.family!r}" + (f", index {scenario.index}" if scenario.index is not None else "")
    header = [
        f"# planmpc scenario {scenario.name}: {origin}",
        f"# from: {scenario.source}" if scenario.source else "# from: (no file)",
        f"# fingerprint: {scenario.fingerprint}",
        f"# params: {json.dumps(scenario.params, sort_keys=True, allow_nan=False)}",
        "",
    ]
    return "\n".join(header) + dumps(scenario.data)


def write_scenario(scenario: Scenario, directory: str | Path) -> Path:
    """Write ``scenario`` to ``<directory>/<name>.toml`` atomically; the file written."""
    directory = ensure_directory(directory)
    target = directory / f"{scenario.name}.toml"
    fd, tmp = tempfile.mkstemp(prefix=f".{scenario.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(scenario_text(scenario))
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a problem file is for anyone to read
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def emit(family: Family, indices: Iterable[int] | None, directory: str | Path) -> list[Path]:
    """Write scenarios ``indices`` of ``family`` (None: 0 .. count - 1) into ``directory``.

    Returns
    -------
    list of Path
        The files written, in the order of ``indices``.
    """
    ensure_directory(directory)
    chosen = range(family.count) if indices is None else indices
    return [write_scenario(family.scenario(i), directory) for i in chosen]
