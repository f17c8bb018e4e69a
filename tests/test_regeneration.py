"""Regenerating the figures leaves the committed files as they were when the numbers did not
change: no time of writing, no patch versions, no wall-clock timings in ``paper_figs/*.json``
(they go to the git-ignored ``paper_figs/timings/``), and a rerun writes the same bytes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from coords.experiments import load
from coords.experiments._common import TIMING_KEY, TIMINGS_DIR, split_timings, versions

COMMITTED = Path(__file__).resolve().parents[1] / "paper_figs"
RELEASE = re.compile(r"^\d+\.\d+$")


def _keys(obj):
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield key
            yield from _keys(value)
    elif isinstance(obj, list):
        for value in obj:
            yield from _keys(value)


@pytest.mark.parametrize("path", sorted(COMMITTED.glob("*.json")), ids=lambda p: p.stem)
def test_committed_results_hold_nothing_that_changes_from_run_to_run(path):
    result = json.loads(path.read_text())
    assert "written" not in result
    patch = {k: v for k, v in result["versions"].items() if v is not None and not RELEASE.match(v)}
    assert not patch, f"{path.name} records patch versions {patch}"
    timings = sorted({k for k in _keys(result) if isinstance(k, str) and TIMING_KEY.search(k)})
    assert not timings, f"{path.name} holds wall-clock timings {timings}"


def test_split_timings_moves_timing_keys_at_any_depth():
    result = {"h": [1, 2], "rows": [{"err": 0.1, "seconds": 2.0}, {"err": 0.2}],
              "summary": {"rate": 2.0, "seconds_at_1e-3": 0.5}, "median_ms_per_frame": 4.0,
              "timestep": 3, "fem_over_bem_time_at_1e-3": 1.5}
    kept, timings = split_timings(result)
    assert kept == {"h": [1, 2], "rows": [{"err": 0.1}, {"err": 0.2}], "summary": {"rate": 2.0},
                    "timestep": 3}
    assert timings == {"rows": [{"seconds": 2.0}, None], "summary": {"seconds_at_1e-3": 0.5},
                       "median_ms_per_frame": 4.0, "fem_over_bem_time_at_1e-3": 1.5}
    assert split_timings({"a": [1, {"b": 2}]}) == ({"a": [1, {"b": 2}]}, None)


def test_a_rerun_writes_the_same_bytes(tmp_path):
    """Two quick runs write identical files (claim values included: nothing random, no timing
    in the result), so test_experiments' comparison with the committed values measures what
    quick mode changes, not noise."""
    first, second = tmp_path / "first", tmp_path / "second"
    for out in (first, second):
        load("square_self_maps").run(out, quick=True)
    for name in ("square_self_maps.json", "square_self_maps.png"):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    run = json.loads((first / TIMINGS_DIR / "square_self_maps.json").read_text())
    assert run["experiment"] == "square_self_maps" and re.match(r"\d{4}-\d\d-\d\d \d\d:", run["written"])
    assert run["versions"] == versions()  # the full (patch) versions


def test_timings_are_written_beside_not_into_the_result(tmp_path):
    from coords.experiments._common import write_result

    returned = write_result(tmp_path, "demo", {"rows": [{"err": 1.0, "seconds": 0.25}]})
    assert returned["rows"][0]["seconds"] == 0.25
    assert json.loads((tmp_path / "demo.json").read_text())["rows"] == [{"err": 1.0}]
    run = json.loads((tmp_path / TIMINGS_DIR / "demo.json").read_text())
    assert run["timings"] == {"rows": [{"seconds": 0.25}]}


def test_values_are_written_to_twelve_significant_digits(tmp_path):
    from coords.experiments._common import DIGITS, write_result

    write_result(tmp_path, "demo", {"x": 1 / 3, "y": 0.1 + 0.2, "n": 3, "ok": True})
    text = (tmp_path / "demo.json").read_text()
    assert '"x": 0.' + "3" * DIGITS + "," in text and '"y": 0.3,' in text
    assert '"n": 3,' in text and '"ok": true' in text
