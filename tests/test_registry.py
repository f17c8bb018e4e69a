"""The registries, option handling, evaluation arguments, the evaluation engine and the result
object; a missing backend (libigl) leaves the rest of the package working."""

from __future__ import annotations

import json
import os
import pkgutil
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import coords
import coords.p2p as p2p
import coords.schemes
from coords import experiments
from coords import evaluation, shapes
from coords.registry import Registry
from coords.fem import FEMScheme

ROOT = Path(__file__).resolve().parents[1]


def test_available_lists_core_schemes():
    names = coords.available()
    assert {"biharmonic_bem", "harmonic_bem", "mean_value"} <= set(names)
    assert names == sorted(names)


def test_unknown_scheme():
    with pytest.raises(ValueError, match="unknown scheme 'nope'; available: .*biharmonic_bem"):
        coords.make("nope", shapes.square())
    with pytest.raises(ValueError, match="unknown scheme 3"):
        coords.make(3, shapes.square())


def test_unknown_option_lists_allowed():
    with pytest.raises(ValueError, match=r"unknown option\(s\) 'virtual'.*allowed: formulation \(default 'consistent'\), max_subedge_length \(default <0.06 x radius / diameter>\), .*collocation \(default 1\)"):
        coords.make("biharmonic_bem", shapes.square(), virtual=2)
    with pytest.raises(ValueError, match="allowed: none"):
        coords.make("mean_value", shapes.square(), virtual_vertices_per_edge=2)


def test_aliases_name_the_chosen_default_schemes():
    """``make("biharmonic")`` / ``make("harmonic")`` are the schemes ALIASES names (the choice
    and its measurement are in coords/scheme.py); an alias is not a registered name."""
    assert coords.ALIASES == {"biharmonic": "biharmonic_bem", "harmonic": "harmonic_bem"}
    for alias, name in coords.ALIASES.items():
        scheme = coords.make(alias, shapes.square())
        assert scheme.name == name and type(scheme) is coords.scheme_class(name)
        assert alias not in coords.available()


def test_make_accepts_cage_or_vertices():
    cage = coords.Cage(shapes.square())
    assert coords.make("mean_value", cage).cage is cage
    assert coords.make("mean_value", shapes.square()).cage.m == 4


def test_register_errors():
    with pytest.raises(TypeError, match="subclass of coords.Scheme"):
        coords.register(int)

    class Nameless(coords.Scheme):
        pass

    with pytest.raises(ValueError, match="must define a non-empty string 'name'"):
        coords.register(Nameless)

    class Clash(coords.Scheme):
        name = "mean_value"

    with pytest.raises(ValueError, match="'mean_value' is already registered"):
        coords.register(Clash)


def test_register_a_new_scheme_and_use_it():
    @coords.register
    class Constant(coords.Scheme):
        """Partition of unity only: every coordinate equals 1/m (for this test)."""
        name = "test_constant"
        lagrange = False
        linear_precision = False

        def _evaluate(self, points, code, index, t, derivatives):
            return {"alpha": np.full((len(points), self.cage.m), 1.0 / self.cage.m)}

    try:
        res = coords.make("test_constant", shapes.square())([[0.5, 0.5]])
        # 1/4 four times: exact; np.allclose's defaults
        assert np.allclose(res.alpha, 0.25)
        assert "test_constant" in coords.available()
    finally:
        coords.scheme.SCHEMES.unregister("test_constant")
    assert "test_constant" not in coords.available()


@pytest.mark.parametrize("kwargs,error,match", [
    ({"points": [0.5, 0.5]}, ValueError, r"points must have shape \(N, 2\), got shape \(2,\)"),
    ({"points": [[0.5, np.nan]]}, ValueError, "points must be finite: 1 row"),
    ({"points": [["a", "b"]]}, TypeError, "points must be an array of real numbers"),
    ({"points": [[0.5, 0.5]], "derivatives": 3}, ValueError, "derivatives must be <= 2"),
    ({"points": [[0.5, 0.5]], "derivatives": 1.0}, TypeError, "derivatives must be an integer"),
    ({"points": [[0.5, 0.5]], "outside": "clip"}, ValueError, "outside must be one of 'nan', 'raise'"),
    ({"points": [[5.0, 5.0]]}, ValueError, "1 of 1 points lie outside the cage"),
])
def test_evaluation_argument_errors(kwargs, error, match):
    scheme = coords.make("mean_value", shapes.square())
    with pytest.raises(error, match=match):
        scheme(**kwargs)


def test_interpolate_errors_and_shapes():
    sq = shapes.square()
    lagrange = coords.make("mean_value", sq)([[0.5, 0.5], [0.25, 0.5]], derivatives=1)
    hermite = coords.make("biharmonic_bem", sq)([[0.5, 0.5], [0.25, 0.5]], derivatives=1)
    f = np.arange(4.0)
    assert lagrange.interpolate(f).shape == (2,)
    assert lagrange.interpolate(np.c_[f, f, f]).shape == (2, 3)
    assert lagrange.gradient(f).shape == (2, 2)
    assert hermite.gradient(np.c_[f, f], np.zeros((4, 2))).shape == (2, 2, 2)
    with pytest.raises(ValueError, match="has no beta coordinates"):
        lagrange.interpolate(f, f)
    with pytest.raises(ValueError, match="interpolates normal derivatives too: pass d"):
        hermite.interpolate(f)
    with pytest.raises(ValueError, match=r"f must have one row per cage vertex/edge: expected shape \(4,\)"):
        lagrange.interpolate(np.arange(5.0))
    with pytest.raises(ValueError, match="d must have the same shape as f"):
        hermite.interpolate(f, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="f must be finite"):
        lagrange.interpolate([0, 1, np.nan, 2])
    with pytest.raises(ValueError, match=r"f must have shape \(4,\) or \(4, k\)"):
        lagrange.interpolate(np.zeros((4, 1, 1)))
    with pytest.raises(ValueError, match="Hessians were not evaluated"):
        lagrange.hessian(f)
    plain = coords.make("mean_value", sq)([[0.5, 0.5]])
    with pytest.raises(ValueError, match="gradients were not evaluated"):
        plain.gradient(f)


# ---------------------------------------------------------------------- the Registry type
class Entry:
    name = "first"


def test_registry_register_get_and_names():
    reg = Registry("widget", lambda obj: isinstance(obj, type), "a class")
    assert reg.register(Entry) is Entry
    assert reg.register(Entry) is Entry  # the same entry again is a no-op
    other = type("Other", (), {})
    reg.register(other, "second")
    assert reg.get("first") is Entry and reg.get("second") is other
    assert reg.names() == ["first", "second"] and list(reg) == ["first", "second"]
    assert "first" in reg and "third" not in reg and 3 not in reg and len(reg) == 2
    reg.unregister("first")
    assert reg.names() == ["second"]


def test_registry_errors():
    reg = Registry("widget", lambda obj: isinstance(obj, type), "a class")
    reg.register(Entry)
    with pytest.raises(TypeError, match=r"register expects a class, got 3"):
        reg.register(3)
    with pytest.raises(ValueError, match=r"widget class Nameless must define a non-empty string 'name'"):
        reg.register(type("Nameless", (), {}))
    with pytest.raises(ValueError, match=r"a widget named 'first' is already registered \(Entry\)"):
        reg.register(type("Clash", (), {"name": "first"}))
    with pytest.raises(ValueError, match=r"a widget named 'first' is already registered \(Entry\)"):
        reg.register(type("Clash", (), {"name": "second"}), "first")  # an explicit name wins
    with pytest.raises(ValueError, match=r"unknown widget 'nope'; available: first$"):
        reg.get("nope")
    with pytest.raises(ValueError, match=r"unknown widget None; available: first"):
        reg.get(None)
    with pytest.raises(ValueError, match=r"unknown widget 'nope'"):
        reg.unregister("nope")
    with pytest.raises(ValueError, match=r"declare expects a non-empty string name for a widget, got ''"):
        reg.declare("", "json")
    reg.declare("lazy", "json")
    with pytest.raises(ValueError, match=r"a widget named 'lazy' is already declared in json"):
        reg.declare("lazy", "csv")


def test_registry_records_a_module_that_fails_to_import():
    reg = Registry("widget", lambda obj: True, "anything", modules_are_entries=True)
    reg.declare("good", "json")
    reg.declare("broken", "coords._no_such_module")
    reg.declare("also_broken", "coords._no_such_module")
    assert reg.names() == ["also_broken", "broken", "good"]  # declared: not imported yet
    reg.load_all()
    assert reg.names() == ["good"] and reg.get("good") is json
    assert list(reg.unavailable()) == ["also_broken", "broken"]
    assert "No module named 'coords._no_such_module'" in reg.unavailable()["broken"]
    with pytest.raises(ImportError, match=r"widget 'broken' is unavailable: importing "
                                          r"coords._no_such_module failed: ModuleNotFoundError"):
        reg.get("broken")
    with pytest.raises(ImportError) as caught:
        reg.get("also_broken")
    assert isinstance(caught.value.__cause__, ModuleNotFoundError)  # the original traceback
    with pytest.raises(ValueError, match=r"unknown widget 'x'; available: good; unavailable: also_broken, broken"):
        reg.get("x")


def test_registry_records_a_module_that_registers_nothing():
    reg = Registry("widget", lambda obj: True, "anything")
    reg.declare("ghost", "json")  # json imports fine but registers no widget
    with pytest.raises(ImportError, match=r"widget 'ghost' is unavailable: json imported but "
                                          r"registered no widget named 'ghost'"):
        reg.get("ghost")


def test_every_registry_error_names_its_kind():
    with pytest.raises(TypeError, match=r"register expects a subclass of coords.p2p.Deformer"):
        p2p.register(coords.Scheme)
    with pytest.raises(ValueError, match=r"p2p method class Nameless must define a non-empty string 'name'"):
        p2p.register(type("Nameless", (p2p.Deformer,), {}))
    with pytest.raises(ValueError, match=r"a p2p method named 'arap' is already registered"):
        p2p.register(type("Clash", (p2p.Deformer,), {"name": "arap"}))
    with pytest.raises(ValueError, match=r"unknown p2p method 'nope'; available: arap, asap"):
        p2p.method_class("nope")
    with pytest.raises(ValueError, match=r"unknown built-in cage 'nope'; available: comb, flower"):
        shapes.builtin.vertices("nope")
    with pytest.raises(ValueError, match=r"unknown experiment 'nope'; available: alpha_positivity"):
        coords.experiments.load("nope")


def test_every_builtin_module_is_declared_and_imports_here():
    """Each scheme module is in the name table (a missing line would hide the scheme), and in
    this environment (every backend installed) nothing is unavailable."""
    modules = {f"coords.schemes.{m.name}" for m in pkgutil.iter_modules(coords.schemes.__path__)}
    assert modules == set(coords.schemes.MODULES.values())
    assert coords.available() == sorted(coords.schemes.MODULES) and coords.unavailable() == {}
    assert p2p.available() == sorted(p2p.MODULES) and p2p.unavailable() == {}
    for name in p2p.available():
        assert p2p.method_class(name).__module__ == p2p.MODULES[name]
    assert sorted(experiments.REGISTRY) == sorted(experiments.EXPERIMENTS)
    assert sorted(experiments.STUDY_REGISTRY) == sorted(experiments.STUDIES)


def test_every_experiment_module_is_an_experiment_or_a_study():
    """Each public module of coords.experiments is registered once, as a figure/claims
    experiment (``run``) or as a study (``main``): none is left unreachable by name."""
    modules = {m.name for m in pkgutil.iter_modules(coords.experiments.__path__) if not m.name.startswith("_")}
    assert not set(experiments.EXPERIMENTS) & set(experiments.STUDIES)
    assert modules == set(experiments.EXPERIMENTS) | set(experiments.STUDIES)
    for name in experiments.STUDIES:
        assert callable(experiments.load(name, study=True).main)
    with pytest.raises(ValueError, match=r"unknown study 'nope'; available: bem_accuracy"):
        experiments.load("nope", study=True)


# ---------------------------------------------------------------------- a missing backend
_WITHOUT_IGL = r"""
import json, sys
sys.modules["igl"] = None  # every "import igl..." now raises ImportError
import numpy as np
import coords, coords.p2p as p2p
from coords import shapes
out = {"available": coords.available(), "unavailable": coords.unavailable(),
       "p2p_available": p2p.available(), "p2p_unavailable": p2p.unavailable(), "errors": {}}
for name in coords.available():  # the others evaluate: partition of unity at interior points
    res = coords.make(name, shapes.l_shape())([[0.5, 0.5], [1.5, 0.5], [0.3, 1.7]])
    out.setdefault("unity", {})[name] = float(np.abs(res.alpha.sum(axis=1) - 1).max())
for name in p2p.available():  # identity targets: the map fixes the control points
    points = [[0.5, 0.5], [2.0, 0.5], [3.5, 0.5]]
    result = p2p.make(name, shapes.rectangle(), points).solve(points)
    out.setdefault("residual", {})[name] = float(np.abs(result.map(points) - points).max())
for name, build in [("bbw", lambda: coords.make("bbw", shapes.rectangle())),
                    ("arap", lambda: p2p.make("arap", shapes.rectangle(), [[0.5, 0.5]]))]:
    try:
        build()
    except ImportError as exc:
        out["errors"][name] = str(exc)
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def without_igl():
    env = dict(os.environ, OMP_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", _WITHOUT_IGL], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_import_coords_survives_a_missing_igl(without_igl):
    # the schemes on libigl meshes (coords.fem), derived here where igl is installed
    on_meshes = {n for n in coords.available() if issubclass(coords.scheme_class(n), FEMScheme)}
    assert on_meshes and set(without_igl["unavailable"]) == on_meshes
    assert without_igl["available"] == sorted(set(coords.available()) - on_meshes)
    for name, reason in without_igl["unavailable"].items():
        assert f"coords.schemes.{name}" in reason and "igl" in reason
    # the schemes that evaluate without igl sum to one to their declared tolerances (all ≤ 1e-10)
    assert max(without_igl["unity"].values()) < 1e-9 and len(without_igl["unity"]) >= 4
    assert without_igl["errors"]["bbw"].startswith("scheme 'bbw' is unavailable: importing "
                                                   "coords.schemes.bbw failed")
    assert "igl" in without_igl["errors"]["bbw"]


def test_import_coords_p2p_survives_a_missing_igl(without_igl):
    # the mesh-based methods: their modules import igl themselves
    on_igl = {n for n in p2p.available() if hasattr(sys.modules[p2p.MODULES[n]], "igl")}
    assert on_igl == {"arap", "asap", "bbw_lbs"}
    assert set(without_igl["p2p_unavailable"]) == on_igl
    assert without_igl["p2p_available"] == sorted(set(p2p.available()) - on_igl)
    assert all("igl" in reason for reason in without_igl["p2p_unavailable"].values())
    # rest targets give the identity (tests/test_p2p_contract.py holds it to 1e-9·diameter)
    assert max(without_igl["residual"].values()) < 1e-6
    assert without_igl["errors"]["arap"].startswith("p2p method 'arap' is unavailable: importing "
                                                    "coords.p2p.arap failed")


_CLI_WITHOUT_IGL = r"""
import sys
sys.modules["igl"] = None
from coords.experiments.__main__ import main as experiments_main
from coords.compare.viewer.cli import command
from coords.compare.viewer.field import main as viewer_main
which, argv = sys.argv[1], sys.argv[2:]
sys.exit(experiments_main(argv) if which == "experiments" else command(viewer_main, "viewer")(argv))
"""


@pytest.mark.parametrize("which, argv", [
    ("experiments", ["biharmonic_fields", "--quick", "--scheme", "biharmonic_fem", "--out", "OUT"]),
    ("viewer", ["--cage", "square", "--scheme", "bbw", "--screenshot", "OUT/v.png"]),
])
def test_command_lines_report_a_missing_backend_in_one_line(which, argv, tmp_path):
    """Asking a command line for a scheme whose backend is missing is a usage error (exit 2,
    one ``error:`` line naming the scheme and the import that failed), not a traceback."""
    argv = [a.replace("OUT", str(tmp_path)) for a in argv]
    done = subprocess.run([sys.executable, "-c", _CLI_WITHOUT_IGL, which, *argv], cwd=ROOT,
                          env=dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg"),
                          capture_output=True, text=True, timeout=600)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and "error:" in lines[0] and "Traceback" not in done.stderr, done.stderr
    assert "is unavailable: importing coords.schemes." in lines[0] and "igl" in lines[0], lines


# ---------------------------------------------------------------------- the evaluation engine
def _watch_chunks(monkeypatch):
    """Record (start, thread) of every chunk the engine runs."""
    seen = []
    run = evaluation.run_chunks

    def watched(work, starts, threads=None):
        def one(start):
            seen.append((start, threading.get_ident()))
            work(start)
        run(one, starts, threads)

    monkeypatch.setattr(evaluation, "run_chunks", watched)
    return seen


# Kernels that evaluate row by row give the same bits in any chunk.  The BEM schemes multiply a
# chunk's basis values by the coefficients with BLAS, whose rounding depends on the number of rows
# (measured: 1e-13 of the largest value for biharmonic_bem on the star, the same with one thread
# and 97-row chunks, so not a threading effect): to rounding, relative to the largest value.
@pytest.mark.parametrize("name,derivatives,relative", [
    ("mean_value", 1, 0.0), ("green", 2, 0.0), ("hermite_mean_value", 1, 0.0),
    ("biharmonic_bem", 2, 1e-12),
])
def test_chunked_threaded_evaluation_equals_one_thread_one_chunk(name, derivatives, relative,
                                                                 monkeypatch):
    scheme = coords.make(name, shapes.star())
    pts = np.random.default_rng(0).uniform(-1, 1, (3000, 2))  # about half outside: NaN rows
    floats = scheme._floats_per_point(derivatives)
    seen = _watch_chunks(monkeypatch)
    with monkeypatch.context() as one:
        one.setattr(evaluation, "NUM_THREADS", 1)
        one.setattr(evaluation, "WORKING_SET_BYTES", 8 * floats * len(pts))
        whole = scheme(pts, derivatives=derivatives, outside="nan")
    assert seen == [(0, threading.get_ident())]  # one chunk, in this thread
    seen.clear()
    monkeypatch.setattr(evaluation, "NUM_THREADS", 2)
    monkeypatch.setattr(evaluation, "WORKING_SET_BYTES", 8 * floats * 97)
    chunked = scheme(pts, derivatives=derivatives, outside="nan")
    assert len(seen) == -(-len(pts) // 97)
    assert threading.get_ident() not in {thread for _, thread in seen}  # on the pool's threads
    assert 0 < whole.inside.sum() < len(pts)
    for key in ("alpha", "beta", "grad_alpha", "grad_beta", "hess_alpha", "hess_beta"):
        one, many = getattr(whole, key), getattr(chunked, key)
        if one is None:
            continue
        assert np.array_equal(np.isnan(one), np.isnan(many)), key  # NaN exactly on the outside rows
        assert np.isnan(one[~whole.inside]).all() and np.isfinite(one[whole.inside]).all(), key
        ok = whole.inside
        if relative == 0.0:
            assert np.array_equal(one[ok], many[ok]), key
        else:
            assert np.abs(one[ok] - many[ok]).max() <= relative * np.abs(one[ok]).max(), key


def test_run_chunks_reraises_a_workers_exception():
    done, failed_in = [], []

    def work(start):
        if start == 3:
            failed_in.append(threading.get_ident())
            raise ArithmeticError(f"chunk {start} failed")
        done.append(start)

    with pytest.raises(ArithmeticError, match="chunk 3 failed"):
        evaluation.run_chunks(work, range(8), threads=2)
    assert failed_in != [threading.get_ident()]  # raised in a worker, re-raised here
    assert sorted(done) == [0, 1, 2, 4, 5, 6, 7]  # the other chunks still ran


def test_run_chunks_threads_run_concurrently():
    # both calls must be inside work at the same time to pass the barrier
    barrier = threading.Barrier(2, timeout=60)
    evaluation.run_chunks(lambda start: barrier.wait(), [0, 1], threads=2)


def test_run_chunks_one_thread_runs_in_order_in_the_caller():
    calls = []

    def work(start):
        calls.append((start, threading.get_ident()))
        if start == 2:
            raise ArithmeticError("chunk 2 failed")

    evaluation.run_chunks(work, [0, 1], threads=1)
    assert calls == [(0, threading.get_ident()), (1, threading.get_ident())]
    calls.clear()
    with pytest.raises(ArithmeticError, match="chunk 2 failed"):
        evaluation.run_chunks(work, range(5), threads=1)
    assert [start for start, _ in calls] == [0, 1, 2]  # stops at the first failure


def test_chunk_size_bounds():
    # memory-bound, thread-bound (n / threads rounded up) and the 256-row floor
    assert evaluation.chunk_size(10**6, evaluation.WORKING_SET_BYTES // 8 // 1000, threads=2) == 1000
    assert evaluation.chunk_size(3001, 1, threads=2) == 1501
    assert evaluation.chunk_size(300, 1, threads=4) == 256


def test_thread_count_from_the_environment(monkeypatch):
    monkeypatch.setenv("COORDS_NUM_THREADS", "3")
    assert evaluation._threads_from_environment() == 3
    monkeypatch.delenv("COORDS_NUM_THREADS")
    assert evaluation._threads_from_environment() == (os.cpu_count() or 1)
    for bad in ("0", "two", "1.5"):
        monkeypatch.setenv("COORDS_NUM_THREADS", bad)
        with pytest.raises(ValueError, match=f"COORDS_NUM_THREADS must be a positive integer .*got '{bad}'"):
            evaluation._threads_from_environment()


def test_evaluation_in_a_given_order_returns_the_callers_rows():
    """``evaluate_rows(order=...)`` cuts the chunks from the permuted rows and writes each row
    where it belongs: the same bits as the unpermuted evaluation (mean_value evaluates row by
    row), NaN exactly on the outside rows."""
    cage = coords.Cage(shapes.star())
    scheme = coords.make("mean_value", cage)
    pts = np.random.default_rng(1).uniform(-1, 1, (1000, 2))
    code, index, t = cage.classify(pts)
    inside = code != coords.geometry.OUTSIDE
    shapes_ = {"alpha": (len(pts), cage.m)}
    order = np.random.default_rng(2).permutation(len(pts))
    calls = []

    def rows_of(rows):
        calls.append(np.asarray(rows))
        return scheme._evaluate(pts[rows], code[rows], index[rows], t[rows], 0)

    floats = 8
    plain = evaluation.evaluate_rows(rows_of, inside, shapes_, floats, threads=1)
    calls.clear()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(evaluation, "WORKING_SET_BYTES", 8 * floats * 97)
        with_order = evaluation.evaluate_rows(rows_of, inside, shapes_, floats, threads=2,
                                              order=order)
    # each chunk: the inside rows among 97 consecutive entries of the order
    expected = [sorted(c[inside[c]]) for c in (order[k:k + 97] for k in range(0, len(pts), 97))]
    assert sorted(sorted(c) for c in calls) == sorted(e for e in expected if e)
    a, b = plain["alpha"], with_order["alpha"]
    assert np.array_equal(np.isnan(a), np.isnan(b)) and np.isnan(b[~inside]).all()
    assert np.array_equal(a[inside], b[inside])
