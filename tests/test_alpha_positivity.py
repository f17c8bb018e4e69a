"""coords.experiments.alpha_positivity: the per-polygon task is pure, the sweep is scheduler-independent,
the noise-aware sign metric finds the harmonic coordinates non-negative."""

from __future__ import annotations

import json
from pathlib import Path

import re

import cli_checks
import numpy as np
import pytest

from coords.experiments import alpha_positivity as ap

PROG = "python -m experiments.alpha_positivity"


def _refused(capsys, argv, message):
    """``main(argv)`` exits with status 2 and the one stderr line ``PROG: error: message``."""
    cli_checks.one_error_line(capsys, ap.main, argv, PROG,
                              "^" + re.escape(f"{PROG}: error: {message}") + "$", exits=True)

#: three small polygons, one of each kind
TASKS = [(ap.SEED, i, s, k) for i, (s, k) in enumerate([(5, "convex"), (6, "star"), (7, "simple")])]


@pytest.mark.slow  # 15-35 s: BEM set-ups at the library defaults
def test_polygon_task_is_deterministic():
    first = ap.polygon_task(*TASKS[2])
    again = ap.polygon_task(*TASKS[2])
    assert first == again
    assert set(first["schemes"]) == set(ap.SCHEMES)
    for numbers in first["schemes"].values():
        assert 0 <= numbers["all_positive_fraction"] <= numbers["positive_fraction"] <= 1
        assert 0 <= numbers["decided_fraction"] <= 1 and numbers["epsilon"] >= 0
        assert -0.5 < numbers["negative_mass"] <= numbers["negative_mass_beyond_noise"] <= 0
    assert first["schemes"]["mean_value"]["epsilon"] == 0  # closed form: the strict sign
    # polygon index i does not depend on the length of the sweep
    assert ap.schedule(ap.SEED, 5)[:3] == ap.schedule(ap.SEED, 3)
    np.testing.assert_array_equal(ap.polygon(*TASKS[1]), ap.polygon(*TASKS[1]))


def test_polygon_kinds():
    import coords

    convex = coords.Cage(ap.polygon(ap.SEED, 0, 12, "convex"))
    assert np.all(convex.interior_angles < np.pi)
    with pytest.raises(ValueError, match="unknown polygon kind 'x'"):
        ap.polygon(ap.SEED, 0, 5, "x")


@pytest.mark.slow  # 15-35 s: BEM set-ups at the library defaults
def test_sweep_is_identical_on_one_and_two_workers():
    serial = ap.sweep(TASKS, scheduler="sync")
    assert [r["index"] for r in serial] == [0, 1, 2]
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster):
        parallel = ap.sweep(TASKS, scheduler=cluster.scheduler_address)  # the --scheduler path
    assert parallel == serial


def test_bad_scheduler_address_is_one_error_line(capsys, tmp_path, monkeypatch):
    # nothing listens on port 1: the refusal, not the wait, is under test
    monkeypatch.setattr(ap, "CONNECT_TIMEOUT", "1s")
    with pytest.raises(ValueError, match=r"^scheduler: cannot connect to dask scheduler 'tcp://127.0.0.1:1'"):
        ap.sweep(TASKS[:1], scheduler="tcp://127.0.0.1:1")
    # the study has announced itself on stdout before it meets the scheduler: only stderr is one line
    with pytest.raises(SystemExit) as exit_info:
        ap.main(["--scheduler", "tcp://127.0.0.1:1", "--polygons", "1", "--out", str(tmp_path / "not-written")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"{PROG}: error: --scheduler: "), err


def test_sign_numbers_by_hand():
    # 2 samples x 3 columns, ε = 0.1: |α| > ε at 4 of 6 entries, 3 of them positive
    alpha = np.array([[1.2, -0.05, -0.15], [0.5, 0.45, 0.05]])
    n = ap.sign_numbers(alpha, 0.1)
    # ratios of small counts and sums of given numbers: rounding only (measured 0); default rel 1e-6
    assert n["decided_fraction"] == pytest.approx(4 / 6)
    assert n["positive_area_fraction"] == pytest.approx(3 / 4)
    total = np.abs(alpha).sum()
    assert n["negative_mass"] == pytest.approx(-0.2 / total)
    assert n["negative_mass_beyond_noise"] == pytest.approx(-0.15 / total)
    assert n["measurably_negative"] and n["min_alpha"] == -0.15
    assert n["positive_fraction"] == pytest.approx(4 / 6) and n["all_positive_fraction"] == 0.5
    # within the noise nothing is judged negative, and with nothing above it no fraction is given
    calm = ap.sign_numbers(alpha, 0.2)
    assert not calm["measurably_negative"] and calm["negative_mass_beyond_noise"] == 0
    assert ap.sign_numbers(alpha, 2.0)["positive_area_fraction"] is None


@pytest.mark.slow  # 15-35 s: BEM set-ups at the library defaults
def test_harmonic_coordinates_are_non_negative_beyond_noise():
    """The harmonic coordinates are non-negative (maximum principle): the noise-aware metric must
    say so where the strict count does not (the simple 7-gon has BEM values below 0)."""
    rows = [ap.polygon_task(*t) for t in TASKS]
    harmonic = [r["schemes"][ap.HARMONIC] for r in rows]
    assert not any(h["measurably_negative"] for h in harmonic)
    assert all(h["positive_area_fraction"] == 1.0 for h in harmonic)
    assert any(h["min_alpha"] < 0 for h in harmonic)  # the strict count sees noise
    assert ap.metric_check(rows)["harmonic_measurably_negative"] == 0


@pytest.mark.slow
def test_estimated_error_bounds_the_error_against_the_references():
    """ε (the coarse-solve estimate) bounds the error against the lightning / refined references
    on a small convex polygon (the committed run's three calibration polygons are checked by
    test_committed_sweep_passes_the_metric_check)."""
    for label, numbers in ap.calibration_task(*TASKS[0])["schemes"].items():
        assert numbers["error"] <= numbers["estimate"], (label, numbers)


@pytest.mark.parametrize("folder, polygons", [("", ap.POLYGONS), ("alpha_positivity_200", 200)])
def test_committed_sweep_passes_the_metric_check(folder, polygons):
    """The committed runs (the 9-polygon one of ``python -m experiments`` and the 200-polygon one
    beside it): no provably non-negative coordinates measurably negative, though the strict
    count finds harmonic negatives; ε bounded the reference errors on the calibration polygons;
    the claims read the noise-aware metric."""
    path = Path(__file__).resolve().parent.parent / "paper_figs" / folder / f"{ap.NAME}.json"
    data = json.loads(path.read_text())
    assert data["parameters"]["polygons"] == polygons and not data["parameters"]["quick"]
    assert data["parameters"]["sizes"] == ap.sizes(ap.SEED, polygons)
    check = data["measured"]["metric_check"]
    assert check["harmonic_measurably_negative"] == 0 and check["mean_value_convex_measurably_negative"] == 0
    assert check["harmonic_strictly_negative"] > 0
    assert all(ratio <= 1 for ratio in data["measured"]["noise"]["error_over_estimate"].values())
    for c in data["claims"]:
        label = ap.BIHARMONIC[c["claim"].rsplit("(", 1)[1].rstrip(")")]
        assert c["value"] == data["measured"][label]["median_positive_area_fraction"]
    assert data["parameters"]["polygons"] == len(data["per_polygon"])


def test_scaling_refuses_a_bad_count(capsys, tmp_path):
    with pytest.raises(ValueError, match=r"^scaling: expected a positive integer, got 0"):
        ap.scaling(0)
    _refused(capsys, ["--scaling", "0", "--out", str(tmp_path)],
             "argument --scaling: expected a positive integer, got '0'")


def test_workers_errors_name_the_argument(capsys, tmp_path):
    """--workers sizes the default local cluster: a bad count, or a count beside a scheduler of
    one's own, is a ValueError naming ``workers`` and one error line on the command line."""
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match=r"^workers: expected a positive integer, got "):
            ap.study(tmp_path / "not-written", workers=bad)
    with pytest.raises(ValueError, match=r"^workers: sets the size of the default local cluster; with "
                                         r"scheduler 'sync' the workers are that scheduler's"):
        with ap.computing("sync", 1):
            pass
    _refused(capsys, ["--workers", "1", "--scheduler", "threads", "--polygons", "1", "--out", str(tmp_path / "x")],
             "--workers: sets the size of the default local cluster; with scheduler 'threads' the "
             "workers are that scheduler's (give one or the other)")
    _refused(capsys, ["--workers", "0", "--out", str(tmp_path)],
             "argument --workers: expected a positive integer, got '0'")
    assert not (tmp_path / "x").exists() and not (tmp_path / "not-written").exists()


def _pair(a, b):
    return (a, b)


def test_on_done_sees_every_job_once_on_a_one_worker_cluster():
    """computing(workers=1, on_done=...) runs the jobs on a 1-process local cluster and reports
    each job's position and result as it finishes, duplicates (the same dask key) included; the
    results come back in job order, as on the synchronous scheduler."""
    jobs = [(_pair, (1, 2)), (_pair, (3, 4)), (_pair, (1, 2))]
    for scheduler, workers in (("sync", None), (None, 1)):
        seen = []
        with ap.computing(scheduler, workers, on_done=lambda i, r: seen.append((i, r))) as compute:
            assert compute(jobs) == [(1, 2), (3, 4), (1, 2)]
        assert sorted(seen) == [(0, (1, 2)), (1, (3, 4)), (2, (1, 2))], (scheduler, seen)


def test_scaling_refuses_a_scheduler(capsys, tmp_path):
    _refused(capsys, ["--scaling", "1", "--scheduler", "sync", "--out", str(tmp_path)],
             "--scheduler: --scaling times its own fresh local clusters (size: --workers)")
    with pytest.raises(ValueError, match=r"^workers: expected a positive integer, got 0"):
        ap.scaling(1, workers=0)


def test_scaling_extrapolations_by_hand():
    """The wall fit through t(2) = 30 s and t(4) = 50 s is 10 s + 10 s per polygon; the CPU
    extrapolation is the mean task CPU time of the larger run (1, 2, 3, 6 s: 3 s) times the
    target, over the workers for the wall time of an idle cluster."""
    timed = {2: [{"seconds": 9.0, "cpu_seconds": 8.0}] * 2,
             4: [{"seconds": 2 * c, "cpu_seconds": c} for c in (1.0, 2.0, 3.0, 6.0)]}
    out = ap.extrapolate({4: 50.0, 2: 30.0}, timed, target=1000, workers=2)
    # sums and ratios of small exact numbers: rounding only; default rel 1e-6
    assert out["polygons"] == [2, 4] and out["wall_seconds"] == [30.0, 50.0]
    assert out["per_polygon_seconds"] == pytest.approx(10.0) and out["overhead_seconds"] == pytest.approx(10.0)
    assert out["target_seconds"] == pytest.approx(10_010.0)
    assert out["cpu_seconds_per_polygon"] == pytest.approx(3.0)
    assert out["task_seconds_per_polygon"] == pytest.approx(6.0)
    assert out["target_cpu_seconds"] == pytest.approx(3000.0)
    assert out["target_wall_per_worker_seconds"] == pytest.approx(1500.0)


def test_finished_rows_from_a_log_cut_short(tmp_path):
    """--resume reuses a logged row only for the same job (calibration or polygon) and the same
    index, size and kind; a line cut short by a stopped sweep, or not a {what: row} object, is
    skipped; no log: nothing reused."""
    log = tmp_path / "progress.jsonl"
    row = {"index": 1, "size": 18, "kind": "star", "schemes": {}}
    log.write_text(json.dumps({"polygon": row}) + "\n"
                   + json.dumps({"calibration": {**row, "index": 3, "size": 8, "kind": "convex"}}) + "\n"
                   + "[1, 2]\n" + '{"polygon": {"index": 2, "si')
    jobs = [("polygon", (ap.SEED, 1, 18, "star")),        # logged
            ("calibration", (ap.SEED, 1, 18, "star")),    # logged as a polygon, not as a calibration
            ("polygon", (ap.SEED, 1, 12, "star")),        # another size (quick mode caps the sizes)
            ("calibration", (ap.SEED, 3, 8, "convex")),   # logged
            ("polygon", (ap.SEED, 2, 31, "simple"))]      # its line was cut short
    assert ap.finished_rows(log, jobs) == [row, None, None, {**row, "index": 3, "size": 8, "kind": "convex"}, None]
    assert ap.finished_rows(tmp_path / "missing.jsonl", jobs) == [None] * len(jobs)


@pytest.mark.slow  # a quick sweep of one polygon (the calibration's lightning fits), then its resumption
def test_resumed_sweep_writes_the_same_result(tmp_path):
    ap.study(tmp_path / "a", quick=True, polygons=1)
    log = tmp_path / "a" / "timings" / f"{ap.NAME}_progress.jsonl"
    lines = log.read_text().splitlines()
    assert len(lines) == len(ap.QUICK_CALIBRATION) + 1
    (tmp_path / "b" / "timings").mkdir(parents=True)
    # the polygon's line dropped and the last calibration's cut short, as by a stopped sweep
    kept = [line for line in lines if '"polygon"' not in line]
    (tmp_path / "b" / "timings" / log.name).write_text("\n".join(kept[:-1] + [kept[-1][:50]]))
    ap.study(tmp_path / "b", quick=True, polygons=1, resume=True)
    # the written results (the task timings are moved to timings/)
    written = [json.loads((tmp_path / d / f"{ap.NAME}.json").read_text()) for d in "ab"]
    for key in ("parameters", "measured", "per_polygon", "claims"):
        assert written[1][key] == written[0][key], key
    assert len((tmp_path / "b" / "timings" / log.name).read_text().splitlines()) == len(kept) + 1
