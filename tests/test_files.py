"""Output files: an interrupted write leaves the old file (or directory) or none, never a truncated one."""

from __future__ import annotations

import csv
import json

import pytest

from planmpc.cli import main
from planmpc.errors import InputError
from planmpc.files import atomic_open, atomic_path, check_figure_file, check_output_dir, staged_directory


def leftovers(directory):
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def test_atomic_open_keeps_the_old_file_when_interrupted(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(target, "w") as fh:
            fh.write("new, half")
            raise KeyboardInterrupt
    assert target.read_text() == "old\n" and leftovers(tmp_path) == []
    with atomic_open(target, "w") as fh:
        fh.write("new\n")
    assert target.read_text() == "new\n" and leftovers(tmp_path) == []


def test_atomic_path_leaves_no_file_when_there_was_none(tmp_path):
    target = tmp_path / "fig.png"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"partial")
            raise RuntimeError("disk full")
    assert not target.exists() and leftovers(tmp_path) == []


def test_an_interrupted_plan_csv_leaves_the_old_file(tmp_path, capsys, monkeypatch):
    target = tmp_path / "t.csv"
    assert main(["plan", "paper-fig4", "--csv", str(target), "-q"]) == 0
    before = target.read_text()
    rows = list(csv.reader(before.splitlines()))
    assert rows[0][:2] == ["t_s", "s_m"] and len(rows) > 100

    real_writer = csv.writer

    class Interrupting:
        def __init__(self, fh):
            self._w, self._n = real_writer(fh), 0

        def writerow(self, row):
            self._n += 1
            if self._n == 50:
                raise KeyboardInterrupt
            return self._w.writerow(row)

    monkeypatch.setattr(csv, "writer", Interrupting)
    assert main(["plan", "hairpin", "--csv", str(target), "-q"]) == 130
    assert target.read_text() == before and leftovers(tmp_path) == []


def test_an_interrupted_experiment_leaves_the_old_run_whole(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert main(["experiment", "paper-fig4", "--out", str(out), "-q"]) == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    assert json.loads(old["metrics.json"])["problem"] == "paper-fig4"

    import planmpc.report.experiment_report as report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "plot_speeds", interrupted)  # after two figures are written
    assert main(["experiment", "paper-fig4", "--out", str(out), "--seed", "1", "-q"]) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old
    assert leftovers(tmp_path) == []


def test_staged_directory_replaces_the_old_one_whole(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.txt").write_text("old a")
    (out / "b.txt").write_text("old b")
    with staged_directory(out, ("a.txt", "b.txt")) as stage:
        (stage / "a.txt").write_text("new a")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt"] and (out / "a.txt").read_text() == "new a"
    assert leftovers(tmp_path) == []


def test_output_checks(tmp_path):
    (tmp_path / "x").write_text("")
    with pytest.raises(InputError, match="not a directory"):
        check_output_dir(tmp_path / "x")
    with pytest.raises(InputError, match="x"):
        check_output_dir(tmp_path / "x" / "sub")
    new = check_output_dir(tmp_path / "a" / "b")  # parents are created, the directory itself by the writer
    assert new.parent.is_dir()
    with pytest.raises(InputError, match=r"\.png"):
        check_figure_file(tmp_path / "fig.bmp")
    assert check_figure_file(tmp_path / "fig.SVG").name == "fig.SVG"


def test_the_current_directory_is_never_replaced(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for target in (".", str(tmp_path), str(tmp_path.parent)):
        with pytest.raises(InputError, match="other than the current one"):
            check_output_dir(target)
