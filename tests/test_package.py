"""The package surface: subpackages reachable after ``import coords`` (imported on first
access), the console scripts named in pyproject.toml, the wheel's top-level names, the
checkout's ``python -m compare.X`` / ``python -m experiments`` commands, and the progress lines
of the long-running commands."""

from __future__ import annotations

import importlib
import io
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib
import zipfile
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
        "deformer = coords.p2p.make('mls_rigid', coords.shapes.rectangle(), [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]])\n"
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


def test_every_public_submodule_is_an_attribute_after_import_coords():
    """In a fresh interpreter, after only ``import coords``: every public submodule of coords,
    of coords.compare and of each library subpackage (pkgutil's listing, so a new module cannot
    be missed) is reachable by attribute access from ``coords`` (imported then, if it was not).
    Not walked: coords.experiments' modules (reached by name: ``coords.experiments.load``) and
    the viewer's (commands: ``python -m compare.viewer``)."""
    code = ("import importlib, json, pkgutil, coords\n"
            "missing, stack = [], ['coords']\n"
            "while stack:\n"
            "    package = stack.pop()\n"
            "    module = importlib.import_module(package)\n"
            "    for info in pkgutil.iter_modules(module.__path__):\n"
            "        if info.name.startswith('_') or package in ('coords.experiments', 'coords.compare.viewer'):\n"
            "            continue\n"
            "        target = coords\n"
            "        try:\n"
            "            for part in f'{package}.{info.name}'.split('.')[1:]:\n"
            "                target = getattr(target, part)\n"
            "        except AttributeError:\n"
            "            missing.append(f'{package}.{info.name}')\n"
            "            continue\n"
            "        if info.ispkg:\n"
            "            stack.append(f'{package}.{info.name}')\n"
            "print(json.dumps(missing))\n")
    done = run_python(code)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match=r"module 'coords' has no attribute 'no_such_thing'"):
        coords.no_such_thing  # noqa: B018


def console_scripts() -> dict:
    """``[project.scripts]`` of pyproject.toml: command name -> ``module:function``."""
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


def build_wheel(tmp_path) -> Path:
    """``python -m build --wheel`` of a copy of the checkout's tracked files (the top-level
    ``compare/`` and ``experiments/`` folders included), so the checkout gets no build/ or
    egg-info; returns the wheel."""
    source = tmp_path / "source"
    files = subprocess.run(["git", "ls-files", "pyproject.toml", "README.md", "coords", "compare", "experiments"],
                           cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for name in files:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, source / name)
    assert (source / "compare" / "benchmark.py").is_file() and (source / "experiments" / "__main__.py").is_file()
    done = subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path / "dist"), str(source)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("coords-*.whl")
    return wheel


@pytest.mark.slow
def test_the_wheel_adds_only_the_name_coords(tmp_path):
    """The built wheel's files all live under ``coords/`` (and its dist-info): no top-level
    ``compare`` or ``experiments``.  Installed with ``--no-deps`` into a fresh virtual
    environment (seeing this one's packages for the dependencies), it adds exactly ``coords``
    and its dist-info to site-packages; from a folder outside the checkout, ``coords`` imports
    from there, the three console scripts run, and ``coords-experiments`` would write into the
    current folder, not next to the package."""
    wheel = build_wheel(tmp_path)
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        info = next(n for n in names if n.endswith(".dist-info/entry_points.txt")).split("/")[0]
        top_level = archive.read(f"{info}/top_level.txt").decode().split()
        entry_points = archive.read(f"{info}/entry_points.txt").decode()
    assert {n.split("/")[0] for n in names} == {"coords", info}
    assert top_level == ["coords"]
    assert "coords/compare/benchmark.py" in names and "coords/experiments/__main__.py" in names
    assert "coords/shapes/data/giraffe.svg" in names  # package data travels too
    assert not any(n.startswith(("tools/", "coords/tools/")) or "make_shapes" in n for n in names)
    for command, target in console_scripts().items():
        assert f"{command} = {target}" in entry_points and target.startswith("coords.")

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=300)
    python, bin_ = venv / "bin" / "python", venv / "bin"
    site = Path(subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               capture_output=True, text=True, check=True).stdout.strip())
    before = set(p.name for p in site.iterdir())
    # --ignore-installed: this environment's editable coords must not count as "already satisfied"
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", "--ignore-installed",
                    str(wheel)], check=True, capture_output=True, timeout=300)
    added = set(p.name for p in site.iterdir()) - before
    assert added == {"coords", info}, added
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*argv):
        return subprocess.run([str(a) for a in argv], cwd=elsewhere, env=env, capture_output=True, text=True,
                              timeout=300)

    done = run(python, "-c", "import coords, coords.p2p\n"
                             "from coords.experiments.__main__ import DEFAULT_OUT, QUICK_OUT, checkout_root\n"
                             "print(coords.__file__, checkout_root(), DEFAULT_OUT, QUICK_OUT)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [str(site / "coords" / "__init__.py"), "None", "paper_figs",
                                   str(Path("paper_figs") / "quick")]
    listed = run(bin_ / "coords-experiments", "--list")
    assert listed.returncode == 0 and listed.stdout.startswith("experiments: alpha_positivity, "), listed.stderr
    refused = run(bin_ / "coords-benchmark", "--grid", "0")
    assert refused.returncode == 2 and refused.stdout == ""
    assert [l for l in refused.stderr.splitlines() if "error:" in l] == [
        "python -m compare.benchmark: error: --grid must be >= 2, got 0"]
    helped = run(bin_ / "coords-view", "--help")
    assert helped.returncode == 0 and helped.stdout.startswith("usage: "), helped.stderr
    assert sorted(p.name for p in elsewhere.iterdir()) == []  # nothing written where they ran


#: the checkout's commands (README, docs) -> the start of their usage line (None: a command
#: without options, checked by its refusal to be imported)
CHECKOUT_COMMANDS = {
    "compare.benchmark": "python -m compare.benchmark",
    "experiments.bem_accuracy": "bem_accuracy.py",
    "experiments.igl_biharmonic_flags": "python -m experiments.igl_biharmonic_flags",
    "experiments.lightning_agreement": "python -m experiments.lightning_agreement",
    "experiments.bem_lightning": "python -m experiments.bem_lightning",
    "experiments.reference_accuracy": "reference_accuracy.py",
    "experiments.singular_convergence": "singular_convergence.py",
    "compare.viewer": "python -m compare.viewer",
    "compare.viewer.p2p": "python -m compare.viewer.p2p",
    "experiments": "python -m experiments",
    "experiments.alpha_positivity": "python -m experiments.alpha_positivity",
}


def test_every_quoted_checkout_command_is_one_of_them():
    """Every ``python -m compare.X`` / ``python -m experiments.X`` quoted in the README, the
    docs, the library's docstrings or the tests is a command of :data:`CHECKOUT_COMMANDS`
    (so a moved module cannot leave a dead command behind)."""
    import re

    files = [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "docs" / "examples").glob("*.py"),
             *(ROOT / "coords").rglob("*.py"), *(ROOT / "tests").glob("*.py")]
    quoted = {}
    for path in files:
        text = " ".join(path.read_text(encoding="utf-8").split())  # commands broken across lines too
        for command in re.findall(r"python3? -m ((?:compare|experiments)(?:\.\w+)*)", text):
            if not command.rpartition(".")[2].isupper():  # not a placeholder (compare.X, experiments.NAME)
                quoted.setdefault(command, path.relative_to(ROOT).as_posix())
    assert "experiments.bem_accuracy" in quoted  # the scan finds the README's quote
    unknown = {c: where for c, where in quoted.items() if c not in CHECKOUT_COMMANDS}
    assert not unknown, unknown


def test_the_checkouts_commands_run_their_coords_module():
    """Every ``python -m compare.X`` / ``python -m experiments...`` the README and the docs name
    runs from the checkout (the thin top-level folders) and reaches its ``coords`` module's
    command line: ``--help`` exits 0 with that command's usage (all run as ``python -m`` does,
    by runpy, in one fresh process)."""
    with_options = {c: u for c, u in CHECKOUT_COMMANDS.items() if u is not None}
    code = ("import contextlib, io, json, runpy, sys\n"
            "usage = {}\n"
            f"for command in {sorted(with_options)!r}:\n"
            "    sys.argv = [command, '--help']\n"
            "    out = io.StringIO()\n"
            "    try:\n"
            "        with contextlib.redirect_stdout(out):\n"
            "            runpy.run_module(command, run_name='__main__', alter_sys=True)\n"
            "    except SystemExit as exc:\n"
            "        usage[command] = (exc.code, out.getvalue().splitlines()[0])\n"
            "print(json.dumps(usage))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    usage = json.loads(done.stdout.strip().splitlines()[-1])
    assert sorted(usage) == sorted(with_options)
    for command, prog in with_options.items():
        status, line = usage[command]
        assert status == 0 and line.startswith(f"usage: {prog} "), (command, line)
    for command in set(CHECKOUT_COMMANDS) - set(with_options):
        with pytest.raises(ImportError, match=rf"{command} is the checkout's command only; import coords\.{command}"):
            importlib.import_module(command)


def test_checkout_entry_points_are_not_libraries():
    """Importing a checkout command module (not running it) names the module to import instead."""
    with pytest.raises(ImportError, match=r"compare\.benchmark is the checkout's command only; "
                                          r"import coords\.compare\.benchmark"):
        importlib.import_module("compare.benchmark")


def test_heartbeat_prints_while_the_block_runs_and_not_after():
    from coords._progress import heartbeat

    stream = io.StringIO()
    with heartbeat("[1/2] thing", every=0.05, stream=stream):
        time.sleep(0.3)
    lines = stream.getvalue().splitlines()
    assert len(lines) >= 2
    assert all(line.startswith("[1/2] thing: still running, ") and line.endswith(" s") for line in lines)
    count = len(lines)
    time.sleep(0.2)
    assert len(stream.getvalue().splitlines()) == count  # stopped with the block
    quiet = io.StringIO()
    with heartbeat("short", every=30, stream=quiet):
        pass
    assert quiet.getvalue() == ""
    with pytest.raises(ValueError, match=r"every must be > 0 seconds, got 0"):
        with heartbeat("x", every=0):
            pass
