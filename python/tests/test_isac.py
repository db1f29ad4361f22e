"""The `isac` package against the `isac` binary: scenarios and `--set`
errors, a whole run, the stages one at a time, scoring and campaigns."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import isac
from isac import _tables

from conftest import REPO, read_jsonl

CPI = 20


def test_scenarios_lists_the_embedded_scenes_with_descriptions():
    names = isac.scenarios()
    assert {"paper-3uav", "paper-3uav-ideal", "single-target"} <= set(names)
    assert all(d for d in names.values()), "every embedded scene has a description"


def test_scenario_from_name_path_and_text_agree():
    by_name = isac.Scenario.load("paper-3uav")
    path = REPO / "scenarios" / "paper-3uav.toml"
    by_path = isac.Scenario.load(path)
    by_text = isac.Scenario.from_toml(path.read_text(), name="paper-3uav")
    assert by_name.name == by_path.name == by_text.name == "paper-3uav"
    assert by_name.origin == "embedded:paper-3uav"
    assert by_path.origin == str(path)
    assert by_text.origin == "text:paper-3uav.toml"
    assert by_name.cpi_count == by_text.cpi_count > 0
    assert by_name.tracker == by_text.tracker


def test_set_applies_the_override_and_keeps_the_order():
    s = isac.Scenario.load("paper-3uav")
    t = s.copy().set("tracker.preset", "default")
    assert t.overrides == ["tracker.preset=default"]
    assert s.overrides == [], "copy() is independent"
    paper = s.copy().set("tracker.preset", "paper")
    assert paper.tracker != t.tracker, "the paper preset differs from the default one"
    assert paper.copy().set("tracker.gate", 30.0).overrides == [
        "tracker.preset=paper", "tracker.gate=30.0"]
    assert s.set("tracker.preset", "paper") is s


@pytest.mark.parametrize("key,value", [("tracker.no_such_key", 1),
                                       ("tracker.preset", "no-such-preset"),
                                       ("targets.9.rcs_dbsm", 3.0)])
def test_set_errors_are_the_cli_set_errors(isac_bin, tmp_path, key, value):
    s = isac.Scenario.load("paper-3uav")
    with pytest.raises(isac.ScenarioError) as err:
        s.set(key, value)
    assert isinstance(err.value, ValueError)
    assert err.value.field is not None and err.value.field.split("[")[0].split(".")[0] \
        == key.split(".")[0], f"names the field: {err.value.field!r}"
    assert s.overrides == [], "a refused override is not kept"
    proc = subprocess.run([str(isac_bin), "run", "paper-3uav", "--out", str(tmp_path / "r"),
                           "--set", f"{key}={value}"], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert proc.returncode != 0
    # The same error as `--set`'s, word for word, except that the library
    # says "override" where the CLI names its flag.
    said, cli = str(err.value), proc.stderr
    assert "override" in said and "--set" not in said, said
    assert said.replace("override", "--set") in cli, (said, cli)


def test_a_text_scenario_runs_from_its_text_and_the_manifest_says_so(tmp_path):
    text = (REPO / "scenarios" / "paper-3uav.toml").read_text()
    s = isac.Scenario.from_toml(text, name="mine").set("scene.duration_s", 1.28)
    run = isac.run(s, seed=1, out=tmp_path / "run")
    manifest = json.loads((run.path / "manifest.json").read_text())
    # No temporary file stands in for the text: the run names the text.
    assert manifest["scenario_file"] == "text:mine.toml"
    assert manifest["scenario_source"] == text
    assert len(run.metrics_per_cpi) == 2


def test_bad_text_and_missing_names_raise_scenario_errors():
    with pytest.raises(isac.ScenarioError, match="not valid TOML"):
        isac.Scenario.from_toml("this is = = not toml")
    with pytest.raises(isac.ScenarioError, match="not an embedded scenario"):
        isac.Scenario.load("no-such-scene")
    with pytest.raises(ValueError, match="plain file stem"):
        isac.Scenario.from_toml("", name="../x")


#: Summary keys that are wall-clock speed, not metrics of the run.
SPEED_KEYS = ("stage_ms_per_cpi", "realtime_factor")


def metrics(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in SPEED_KEYS}


def test_run_gives_the_cli_tracks_and_summary(paper_run, cli_run):
    assert paper_run.track_records == read_jsonl(cli_run / "tracks.jsonl")
    cli = json.loads((cli_run / "summary.json").read_text())
    assert set(paper_run.summary) == set(cli)
    assert metrics(paper_run.summary) == metrics(cli)
    assert len(paper_run.track_records) > 0
    cli_reports = read_jsonl(cli_run / "detections.jsonl")
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_s"} for r in rs]  # noqa: E731
    assert strip(paper_run.reports) == strip(cli_reports)


def test_run_tables(paper_run):
    s = isac.Scenario.load("paper-3uav")
    assert isinstance(paper_run.truth, pd.DataFrame)
    assert list(paper_run.truth.columns[:3]) == ["t", "target", "x_m"]
    assert paper_run.truth["target"].nunique() == 3
    assert len(paper_run.tracks) == len(paper_run.track_records)
    first = paper_run.track_records[0]
    row = paper_run.tracks.iloc[0]
    assert [row[c] for c in _tables.STATE] == first["state"]
    assert np.array_equal(row["covariance"], np.asarray(first["covariance"]))
    n_det = sum(len(r["detections"]) for r in paper_run.reports)
    assert len(paper_run.detections) == n_det > 0
    assert len(paper_run.reports) == s.cpi_count
    m = paper_run.metrics_per_cpi
    assert isinstance(m, pd.DataFrame) and len(m) == s.cpi_count
    assert m.select_dtypes("number").shape[1] > 0, "numbers come back as numbers"


def test_tables_without_pandas_are_structured_arrays(paper_run, monkeypatch):
    monkeypatch.setattr(_tables, "_pd", None)
    r = isac.open_run(paper_run.path)
    assert isinstance(r.truth, np.ndarray) and r.truth.dtype.names[:2] == ("t", "target")
    assert r.truth["x_m"].dtype == np.float64 and len(r.truth) == len(paper_run.truth)
    assert np.array_equal(r.tracks["id"], paper_run.tracks["id"].to_numpy())
    assert len(r.metrics_per_cpi) == len(paper_run.metrics_per_cpi)
    # And back: the scorer takes the structured arrays.
    assert isac.score("paper-3uav", r.truth, r.tracks, r.reports) \
        == isac.score("paper-3uav", paper_run.truth, paper_run.tracks, paper_run.reports)


def test_channel_frame_through_phy_gives_the_run_detections(paper_run):
    s = isac.Scenario.load("paper-3uav")
    frame = isac.Channel(s, seed=1).cpi(CPI)
    assert frame.dtype == np.complex64 and frame.ndim == 3 and frame.shape[1] == 8
    phy = isac.Phy(s)
    assert phy.shape == frame.shape
    report = phy.process(frame)
    recorded = paper_run.reports[CPI]
    assert report["cpi"] == recorded["cpi"] == CPI
    assert report["t"] == recorded["t"] == s.cpi_time_s(CPI)
    assert report["detections"] == recorded["detections"] and report["detections"]
    # A plain array (the user's own channel) needs its CPI index.
    plain = np.array(frame)
    with pytest.raises(ValueError, match="give `cpi`"):
        phy.process(plain)
    assert phy.process(plain, cpi=CPI)["detections"] == recorded["detections"]
    with pytest.raises(ValueError, match="shape"):
        phy.process(plain[:, :4], cpi=CPI)
    bad = plain.copy()
    bad[0, 1, 2] = np.nan
    with pytest.raises(ValueError, match="occasion 0, port 1, tone 2"):
        phy.process(bad, cpi=CPI)
    with pytest.raises(ValueError, match="CPIs"):
        isac.Channel(s).cpi(s.cpi_count)


def test_tracker_over_the_run_reports_gives_the_run_tracks(paper_run):
    tracker = isac.Tracker(isac.Scenario.load("paper-3uav"))
    records = [rec for rep in paper_run.reports for rec in tracker.step(rep)]
    assert records == paper_run.track_records
    st = tracker.stats
    assert st["reports"] == len(paper_run.reports)
    assert st["detections"] == sum(len(r["detections"]) for r in paper_run.reports)


def test_rd_map_axes_hold_the_detections(paper_run):
    m = paper_run.rd_map(CPI)
    assert m.power_db.shape == (len(m.range_rate_mps), len(m.excess_range_m))
    assert m.power_db.dtype == np.float32
    assert np.all(np.diff(m.excess_range_m) > 0) and np.all(np.diff(m.range_rate_mps) > 0)
    det = paper_run.detections[paper_run.detections["cpi"] == CPI]
    assert len(m.detections) == len(det) > 0
    step_r = m.excess_range_m[1] - m.excess_range_m[0]
    assert np.all(m.detections[:, 0] >= m.excess_range_m[0] - step_r)
    assert np.all(m.detections[:, 0] <= m.excess_range_m[-1] + 2 * step_r)
    # The same map from the stages in Python.
    s = isac.Scenario.load("paper-3uav")
    phy = isac.Phy(s)
    phy.process(isac.Channel(s, seed=1).cpi(CPI))
    again = phy.rd_map()
    assert np.array_equal(again.power_db, m.power_db)


def test_score_is_the_cli_score_and_refuses_off_grid_records(paper_run, isac_bin):
    s = isac.Scenario.load("paper-3uav")
    ours = isac.score(s, paper_run.truth, paper_run.tracks, paper_run.reports)
    d = paper_run.path
    proc = subprocess.run([str(isac_bin), "-q", "score", "paper-3uav", "--truth",
                           str(d / "truth.csv"), "--tracks", str(d / "tracks.jsonl"),
                           "--detections", str(d / "detections.jsonl")],
                          capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    assert ours == json.loads(proc.stdout)
    # The run's own (incremental) scoring agrees to rounding.
    for k in ("coverage", "idf1", "identifiers_per_target"):
        assert ours[k] == pytest.approx(paper_run.summary[k], rel=1e-12)
    assert ours["gospa"]["mean_m"] == pytest.approx(paper_run.summary["gospa"]["mean_m"],
                                                    rel=1e-12)
    # Fewer tracks score worse.
    confirmed = paper_run.tracks[paper_run.tracks["status"] == "confirmed"]
    half = confirmed[confirmed["t"] < confirmed["t"].median()]
    assert isac.score(s, paper_run.truth, half)["coverage"] < paper_run.summary["coverage"]
    off = paper_run.tracks.copy()
    off.loc[off.index[0], "t"] += 0.1
    with pytest.raises(RuntimeError, match="is not the time of any of the scenario"):
        isac.score(s, paper_run.truth, off)


def test_campaign_pairs_the_arms(paper_run):
    s = isac.Scenario.load("paper-3uav")
    tab = isac.campaign(s, seeds=range(1, 3), vs={"tracker.preset": "default"})
    assert isinstance(tab, pd.DataFrame)
    summary = tab.attrs["summary"]
    assert summary["runs"] == 2 and summary["seeds"] == [1, 2]
    row = tab.set_index("metric").loc["coverage"]
    assert row["n_a"] == row["n_b"] == 2
    assert row["diff_mean"] == pytest.approx(row["b_mean"] - row["a_mean"], abs=1e-12)
    # Arm A's seed 1 is the run above.
    per_seed = summary["metrics"]["coverage"]["per_seed"]
    assert per_seed["1"] == pytest.approx(paper_run.summary["coverage"], abs=1e-12)
    with pytest.raises(ValueError, match="contiguous"):
        isac.campaign(s, seeds=[1, 3])
