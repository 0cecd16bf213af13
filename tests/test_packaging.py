"""The package layout in pyproject.toml against the tree: every package listed, every data file shipped."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import planmpc.benchmarks
from planmpc.loader import PROBLEMS_DIR, bundled_problems

ROOT = Path(__file__).resolve().parent.parent
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
MAPPED = {"planmpc.problems": "problems", "planmpc.benchmarks": "benchmarks"}


def _directory(package: str) -> Path:
    mapped = SETUPTOOLS.get("package-dir", {}).get(package)
    return ROOT / mapped if mapped is not None else ROOT.joinpath(*package.split("."))


def test_every_package_of_the_tree_is_listed_and_every_listed_one_exists():
    in_tree = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "planmpc").rglob("__init__.py")}
    in_tree |= set(MAPPED)
    assert set(SETUPTOOLS["packages"]) == in_tree
    assert SETUPTOOLS["package-dir"] == MAPPED
    for package in SETUPTOOLS["packages"]:
        assert (_directory(package) / "__init__.py").is_file(), package


def test_the_top_level_directories_hold_the_only_copy():
    assert not (ROOT / "planmpc" / "problems").exists() and not (ROOT / "planmpc" / "benchmarks").exists()
    assert PROBLEMS_DIR.resolve() == (ROOT / "problems").resolve()
    assert Path(planmpc.benchmarks.__file__).resolve().parent == (ROOT / "benchmarks").resolve()
    assert sorted(bundled_problems()) == sorted(p.stem for p in (ROOT / "problems").glob("*.toml"))


def test_every_data_file_of_a_package_matches_its_package_data():
    data = SETUPTOOLS["package-data"]
    for package in SETUPTOOLS["packages"]:
        base = _directory(package)
        subpackages = {_directory(p) for p in SETUPTOOLS["packages"] if p.startswith(package + ".")}
        for file in base.rglob("*"):
            if not file.is_file() or file.suffix in {".py", ".pyc"} or any(d in file.parents for d in subpackages):
                continue
            relative = file.relative_to(base).as_posix()
            assert any(fnmatch.fnmatch(relative, glob) for glob in data.get(package, [])), f"{package}: {relative} is not shipped"
