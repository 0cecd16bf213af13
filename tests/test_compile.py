"""The compile cache: libraries are checksummed, rebuilt when damaged, and shared safely by many processes."""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import casadi as ca
import pytest

from planmpc.dynamics import compile as cc

pytestmark = pytest.mark.skipif(cc._compiler() is None, reason="needs a C compiler")


def _function(name: str = "cache_probe") -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function(name, [x], [ca.vertcat(x[0] * x[1] + ca.sin(x[0]), x[1] ** 3)])


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("PLANMPC_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("PLANMPC_NO_COMPILE", raising=False)
    monkeypatch.setattr(cc, "_LOADED", {})
    monkeypatch.setattr(cc, "on_compile", None)
    return tmp_path


def _replace(file: Path, data: bytes) -> None:
    tmp = file.with_name(file.name + ".damaged")
    tmp.write_bytes(data)
    tmp.replace(file)


def _library(cache: Path) -> Path:
    (lib,) = cache.glob("cache_probe-*.so")
    return lib


def test_a_compiled_function_matches_the_original_and_has_a_checksum(cache: Path) -> None:
    fun = _function()
    out = cc.compiled(fun)
    assert out is not fun
    assert float(out([0.3, 2.0])[0]) == pytest.approx(float(fun([0.3, 2.0])[0]), rel=1e-15)
    lib = _library(cache)
    assert cc.is_valid_library(lib)


@pytest.mark.parametrize("damage", ["truncate", "garbage", "no checksum"])
def test_a_damaged_library_is_rebuilt_not_loaded(cache: Path, damage: str) -> None:
    cc.compiled(_function())
    lib = _library(cache)
    good = lib.read_bytes()
    # Damage a new file put in its place: this process has the old one mapped, and rewriting a
    # mapped library in place would crash it (which is why the cache only ever renames files in).
    if damage == "truncate":
        _replace(lib, good[: len(good) // 3])
    elif damage == "garbage":
        _replace(lib, b"\x7fELF" + b"\0garbage" * 100)
    else:
        lib.with_name(lib.name + cc.CHECKSUM_SUFFIX).unlink()
    assert not cc.is_valid_library(lib)
    cc._LOADED.clear()
    messages: list[str] = []
    cc.on_compile = messages.append
    out = cc.compiled(_function())
    assert len(messages) == 1 and "compiling cache_probe" in messages[0]
    assert cc.is_valid_library(lib)
    assert float(out([1.0, 2.0])[1]) == pytest.approx(8.0)


def test_a_valid_library_is_loaded_without_compiling(cache: Path) -> None:
    cc.compiled(_function())
    cc._LOADED.clear()
    messages: list[str] = []
    cc.on_compile = messages.append
    cc.compiled(_function())
    assert messages == []


def _compile_in_child(cache: str) -> float:
    import os

    os.environ["PLANMPC_CACHE_DIR"] = cache
    from planmpc.dynamics import compile as child

    child.on_compile = None
    out = child.compiled(_function())
    assert out.name() == "cache_probe" and "SXFunction" not in out.class_name()
    return float(out([0.5, 1.5])[0])


def test_processes_that_start_empty_share_one_cache(cache: Path) -> None:
    ctx = mp.get_context("spawn")
    with ctx.Pool(3) as pool:
        values = pool.map(_compile_in_child, [str(cache)] * 3)
    assert len(set(values)) == 1
    assert cc.is_valid_library(_library(cache))
    assert not [p for p in cache.iterdir() if p.name.startswith(".")]  # no temporary file left behind


def test_the_flags_are_part_of_a_library_s_name_and_the_planner_s_passes_have_their_own(cache: Path) -> None:
    from planmpc import native
    from planmpc.planning import passes_c

    compiler = native.find_compiler()
    assert compiler is not None
    source = b"double planmpc_probe(double x) { return 2.0 * x; }\n"
    default = native.cached_library("probe", source, compiler)
    tuned = native.cached_library("probe", source, compiler, flags=passes_c.CFLAGS)
    assert default != tuned and default.exists() and tuned.exists()
    assert passes_c.CFLAGS != native.CFLAGS and "-O3" in passes_c.CFLAGS
