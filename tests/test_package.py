"""The package surface: subpackages reachable after ``import coords`` (imported on first
access), and the console scripts named in pyproject.toml."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

import coords

ROOT = Path(__file__).resolve().parents[1]


def run_python(code: str) -> subprocess.CompletedProcess:
    """``python -c code`` in a fresh process importing this checkout's ``coords``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)


def test_p2p_is_imported_on_first_access_only():
    """A fresh interpreter: ``import coords`` leaves coords.p2p unimported; ``coords.p2p.make``
    then works without an explicit ``import coords.p2p``."""
    done = run_python(
        "import sys, coords\n"
        "print('coords.p2p' in sys.modules)\n"
        "deformer = coords.p2p.make('mls_rigid', coords.shapes.bar(), [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]])\n"
        "print('coords.p2p' in sys.modules, type(deformer).__name__)\n")
    assert done.returncode == 0, done.stderr
    before, after = done.stdout.strip().splitlines()
    assert before == "False"
    assert after.startswith("True ")


def test_every_listed_submodule_is_reachable_and_in_dir():
    for name in coords.SUBMODULES:
        module = getattr(coords, name)
        assert module is importlib.import_module(f"coords.{name}")
        assert name in dir(coords)
    assert "make" in dir(coords)  # the ordinary names stay listed


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match=r"module 'coords' has no attribute 'no_such_thing'"):
        coords.no_such_thing  # noqa: B018


def console_scripts() -> dict:
    """``[project.scripts]`` of pyproject.toml: command name -> ``module:function``."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]


def test_console_scripts_are_the_main_commands():
    assert set(console_scripts()) == {"coords-experiments", "coords-benchmark", "coords-view"}


@pytest.mark.parametrize("command", ["coords-experiments", "coords-benchmark", "coords-view"])
def test_console_script_resolves_to_a_callable(command):
    """Each entry point ``module:function`` imports and names a callable; ``--help`` through it
    exits with status 0 (argparse's exit), so it parses its own command line."""
    module, _, attr = console_scripts()[command].partition(":")
    target = getattr(importlib.import_module(module), attr)
    assert callable(target)
    with pytest.raises(SystemExit) as exit_info:
        target(["--help"])
    assert exit_info.value.code == 0


def test_the_core_library_imports_none_of_the_optional_packages():
    """``import coords`` and building and evaluating schemes of the core install (numpy, scipy,
    numba, libigl, scikit-fem) import none of the extras' packages: pyvista, matplotlib, dask,
    distributed, trimesh (the ``viewer``, ``experiments`` and ``io`` extras)."""
    code = ("import sys, numpy as np, coords\n"
            "cage = coords.Cage(coords.shapes.l_shape())\n"
            "for name in ('mean_value', 'biharmonic_bem', 'harmonic_fem'):\n"
            "    coords.make(name, cage)(np.array([[0.5, 0.5]]))\n"
            "coords.p2p, coords.deform\n"
            "print(sorted(m for m in ('pyvista', 'matplotlib', 'dask', 'distributed', 'trimesh')\n"
            "             if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1"))
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
