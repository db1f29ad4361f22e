"""`isac.stonesoup`: our reports as Stone Soup detections and Stone Soup
tracks back into our scorer."""

from __future__ import annotations

import numpy as np
import pytest
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track

import isac
import isac.stonesoup as iss


def test_feed_carries_every_detection_at_its_report_time(paper_run):
    steps = list(iss.feed(paper_run.reports))
    assert len(steps) == len(paper_run.reports)
    for (stamp, dets), rep in zip(steps, paper_run.reports):
        assert stamp == iss.when(rep["t"])
        assert len(dets) == len(rep["detections"])
        for d in dets:
            assert d.timestamp == stamp and d.measurement_model.ndim_meas == 4


def test_model_maps_a_truth_state_next_to_its_detection(paper_run):
    """At the truth of each target, the model's total range lies within 3
    paper sigmas (18 m) of some detection of the CPI on most CPIs."""
    truth = paper_run.truth
    close = total = 0
    for rep in paper_run.reports[::5]:
        dets = iss.detections_of(rep)
        if not dets:
            continue
        model = dets[0].measurement_model
        for _, row in truth[np.isclose(truth["t"], rep["t"])].iterrows():
            ours = np.array([row[c] for c in ("x_m", "y_m", "z_m", "vx_mps", "vy_mps",
                                              "vz_mps")])
            z = np.asarray(model.function(StateVector(ours[iss.TO_SS])), dtype=float).ravel()
            best = min(abs(float(d.state_vector[0]) - z[0]) for d in dets)
            total += 1
            close += best < 3 * iss.PAPER_SIGMAS[0]
    assert total > 20 and close / total > 0.6, (close, total)


def test_inverse_then_forward_is_the_measurement(paper_run):
    rep = next(r for r in paper_run.reports if r["detections"])
    for det in iss.detections_of(rep):
        try:
            x = det.measurement_model.inverse_function(det)
        except ValueError:
            continue
        z = np.asarray(det.measurement_model.function(x), dtype=float).ravel()
        m = np.asarray(det.state_vector, dtype=float).ravel()
        assert z[0] == pytest.approx(m[0], abs=1e-6)
        assert z[2:] == pytest.approx(m[2:], abs=1e-9)


def test_stone_soup_tracks_score_through_isac_score(paper_run):
    """Stone Soup tracks placed on the truth score full coverage; shifted
    30 m (past the 20 m gate) they score none."""
    s = isac.Scenario.load("paper-3uav")
    truth = paper_run.truth

    def steps(shift_m):
        tracks = {}
        for rep in paper_run.reports:
            stamp = iss.when(rep["t"])
            live = set()
            for _, row in truth[np.isclose(truth["t"], rep["t"])].iterrows():
                ours = np.array([row["x_m"] + shift_m, row["y_m"], row["z_m"],
                                 row["vx_mps"], row["vy_mps"], row["vz_mps"]])
                tr = tracks.setdefault(row["target"], Track())
                tr.append(GaussianState(StateVector(ours[iss.TO_SS]),
                                        CovarianceMatrix(np.eye(6)), timestamp=stamp))
                live.add(tr)
            yield stamp, live

    # Hand-made tracks carry no detection, so no S/N: the scorer takes finite ones.
    with pytest.raises(ValueError, match="last_snr_db nan is not a finite number"):
        isac.score(s, truth, iss.track_records(steps(0.0), paper_run.reports))

    def snr(records):
        return [{**r, "last_snr_db": 10.0} for r in records]

    on = snr(iss.track_records(steps(0.0), paper_run.reports))
    assert {r["id"] for r in on} == {1, 2, 3}
    assert isac.score(s, truth, on)["coverage"] == pytest.approx(1.0)
    off = snr(iss.track_records(steps(30.0), paper_run.reports))
    assert isac.score(s, truth, off)["coverage"] == 0.0
