"""coords.experiments.alpha_positivity: the per-polygon task is pure, the sweep is scheduler-independent."""

from __future__ import annotations

import numpy as np
import pytest

from coords.experiments import alpha_positivity as ap

#: three small polygons, one of each kind
TASKS = [(ap.SEED, i, s, k) for i, (s, k) in enumerate([(5, "convex"), (6, "star"), (7, "simple")])]


def test_polygon_task_is_deterministic():
    first = ap.polygon_task(*TASKS[2])
    again = ap.polygon_task(*TASKS[2])
    assert first == again
    assert set(first["schemes"]) == set(ap.SCHEMES)
    for numbers in first["schemes"].values():
        assert 0 <= numbers["all_positive_fraction"] <= numbers["positive_fraction"] <= 1
    # polygon index i does not depend on the length of the sweep
    assert ap.schedule(ap.SEED, 5)[:3] == ap.schedule(ap.SEED, 3)
    np.testing.assert_array_equal(ap.polygon(*TASKS[1]), ap.polygon(*TASKS[1]))


def test_polygon_kinds():
    import coords

    convex = coords.Cage(ap.polygon(ap.SEED, 0, 12, "convex"))
    assert np.all(convex.interior_angles < np.pi)
    with pytest.raises(ValueError, match="unknown polygon kind 'x'"):
        ap.polygon(ap.SEED, 0, 5, "x")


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
    with pytest.raises(SystemExit) as exit_info:
        ap.main(["--scheduler", "tcp://127.0.0.1:1", "--polygons", "1", "--out", str(tmp_path / "not-written")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("python -m experiments.alpha_positivity: error: --scheduler: "), err
