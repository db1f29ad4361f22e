"""Identity metrics: our `isac score` against motmetrics 1.4.0.

motmetrics gets, per frame, the truths as objects and the confirmed tracks as
hypotheses, with `mm.distances.norm2squared_matrix` on horizontal (x, y)
positions and `max_d2 = 20^2`. That function drops pairs with `d^2 > max_d2`,
so its gate is inclusive like ours (`d <= scoring_gate_m`).

* IDF1 / IDP / IDR (Ristani et al. 2016) are global, with no per-frame
  matching, so they are compared on crowded random scenes, to 1e-9.
* Identity switches, fragmentations, mostly / partly / lost tracked, coverage
  (motmetrics `recall`) and the gated horizontal RMSE (`sqrt(motp)`, since
  motp averages the squared distances we feed it) depend on the per-frame
  matching rule, which differs by design: CLEAR-MOT keeps last frame's match
  while it stays inside the gate, ours is a per-CPI optimal assignment within
  a 100 m attribution radius. They are compared only on scenes where every
  rule gives the same matches (`separated_run`).
"""

from __future__ import annotations

import math

import motmetrics as mm
import numpy as np
import pytest
from conftest import GATE_M, Run, Track, Truth, crowded_run, separated_run

ID_METRICS = ["idf1", "idp", "idr", "idtp", "num_objects", "num_predictions"]
CLEAR_METRICS = [
    "num_switches",
    "num_fragmentations",
    "mostly_tracked",
    "partially_tracked",
    "mostly_lost",
    "recall",
    "motp",
    "num_objects",
]


def motmetrics_summary(run: Run, metrics: list[str]) -> dict[str, float]:
    """Feed the run to a motmetrics accumulator and compute `metrics`."""
    acc = mm.MOTAccumulator(auto_id=True)
    # motmetrics 1.4.0 stores object ids as floats: number the target names.
    number = {name: k for k, name in enumerate(sorted({s.target for s in run.truth}))}
    for _, truths, tracks in run.frames():
        objs = np.array([s.pos[:2] for s in truths], dtype=float).reshape(-1, 2)
        hyps = np.array([r.pos[:2] for r in tracks], dtype=float).reshape(-1, 2)
        d2 = mm.distances.norm2squared_matrix(objs, hyps, max_d2=GATE_M**2)
        acc.update([number[s.target] for s in truths], [r.id for r in tracks], d2)
    frame = mm.metrics.create().compute(acc, metrics=metrics, name="run")
    return {k: float(frame[k].iloc[0]) for k in metrics}


def assert_ids_match(ours: dict, ref: dict) -> None:
    assert ours["counts"]["truth_samples"] == ref["num_objects"]
    assert ours["counts"]["track_records"] == ref["num_predictions"]
    for key in ("idf1", "idp", "idr"):
        got, want = ours[key], ref[key]
        assert got is not None, f"{key} is null"
        assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9), f"{key}: isac {got!r} vs motmetrics {want!r}"


@pytest.mark.parametrize("seed", range(100, 112))
def test_idf1_on_random_crowded_scenes(score, seed):
    run = crowded_run(seed)
    ref = motmetrics_summary(run, ID_METRICS)
    # Not a vacuous match: identity is neither perfect nor absent.
    assert 0.1 < ref["idf1"] < 0.9, ref
    assert_ids_match(score(run), ref)


def test_idf1_hand_built(score):
    """One target over 10 frames: id 1 within the gate in frames 0-5, then id 2
    in frames 6-9. Frame 3 of id 1 is exactly 20 m off (inside: the gate is
    inclusive in both). Frame 8 of id 2 is 20.5 m off (outside). So id 1
    earns 6 co-occurrences, id 2 earns 3, and the one-to-one assignment keeps
    id 1: IDTP = 6 over 10 truth samples and 10 records, IDF1 = IDP = IDR = 0.6.
    A tentative record and a false track add nothing to IDTP; the false track
    adds one record: IDP = 6/11, IDF1 = 12/21."""
    truth = [Truth(float(k), "UAV-A", (10.0 * k, 0.0, 40.0)) for k in range(10)]
    tracks = []
    for k in range(10):
        dx, dy = (12.0, 16.0) if k == 3 else (20.5, 0.0) if k == 8 else (1.0, -2.0)
        tracks.append(Track(float(k), 1 if k < 6 else 2, (10.0 * k + dx, dy, 90.0)))
    tracks.append(Track(4.0, 7, (40.0, 0.0, 40.0), status="tentative"))
    tracks.append(Track(5.0, 8, (400.0, 0.0, 40.0)))
    run = Run(truth, tracks)
    ref = motmetrics_summary(run, ID_METRICS)
    assert ref["idtp"] == 6
    for key, want in {"idf1": 12 / 21, "idp": 6 / 11, "idr": 0.6}.items():
        assert math.isclose(ref[key], want, abs_tol=1e-12), (key, ref[key])
    assert_ids_match(score(run), ref)


def clear_mot_compare(ours: dict, ref: dict) -> None:
    pairs = {
        "identity_switches": "num_switches",
        "fragmentations": "num_fragmentations",
        "mostly_tracked": "mostly_tracked",
        "partly_tracked": "partially_tracked",
        "mostly_lost": "mostly_lost",
        "coverage": "recall",
    }
    for ours_key, ref_key in pairs.items():
        got, want = ours[ours_key], ref[ref_key]
        assert math.isclose(got, want, abs_tol=1e-9), f"{ours_key}: isac {got!r} vs motmetrics {ref_key} {want!r}"
    rmse = math.sqrt(ref["motp"])
    assert math.isclose(ours["horizontal_rmse_m"], rmse, rel_tol=1e-9), (ours["horizontal_rmse_m"], rmse)


@pytest.mark.parametrize("seed", range(200, 210))
def test_clear_mot_counts_on_unambiguous_scenes(score, seed):
    run = separated_run(seed)
    ref = motmetrics_summary(run, CLEAR_METRICS)
    # The scenes do switch and fragment (not a vacuous match).
    assert ref["num_switches"] > 0 and ref["num_fragmentations"] > 0, ref
    clear_mot_compare(score(run), ref)


def test_clear_mot_hand_built(score):
    """Target T0 over 12 frames with ids 1 1 1 2 2 - 2 3 3 3 3 3 (frame 5: no
    record): 2 switches (the gap is skipped), 1 fragmentation, covered 11/12
    -> mostly tracked. Target T1, 1 km away, is present in 10 frames and
    covered in 1 (mostly lost), by id 1 migrating from T0 at frame 11, a
    switch for neither (T1 had no previous id)."""
    truth = [Truth(float(k), "T0", (0.0, 0.0, 30.0)) for k in range(12)]
    truth += [Truth(float(k), "T1", (1000.0, 0.0, 30.0)) for k in range(2, 12)]
    ids = [1, 1, 1, 2, 2, None, 2, 3, 3, 3, 3, 3]
    tracks = [Track(float(k), i, (3.0, 4.0, 80.0)) for k, i in enumerate(ids) if i is not None]
    tracks.append(Track(11.0, 1, (1000.0, 6.0, 30.0)))
    run = Run(truth, tracks)
    ref = motmetrics_summary(run, CLEAR_METRICS)
    hand = {
        "num_switches": 2,
        "num_fragmentations": 1,
        "mostly_tracked": 1,
        "partially_tracked": 0,
        "mostly_lost": 1,
        "recall": 12 / 22,
        "motp": (11 * 25 + 36) / 12,
    }
    for key, want in hand.items():
        assert math.isclose(ref[key], want, abs_tol=1e-12), (key, ref[key], want)
    clear_mot_compare(score(run), ref)


def test_no_tracks_gives_zero_recall_and_undefined_precision(score):
    """No scored record at all (only a tentative one): IDTP = 0, IDR = IDF1 = 0
    and IDP is 0/0, which we report as null and motmetrics as NaN."""
    run = Run(
        [Truth(float(k), "UAV-A", (0.0, 0.0, 30.0)) for k in range(5)],
        [Track(1.0, 4, (0.0, 0.0, 30.0), status="tentative")],
    )
    ref = motmetrics_summary(run, ID_METRICS)
    assert ref["idf1"] == 0.0 and ref["idr"] == 0.0 and math.isnan(ref["idp"])
    ours = score(run)
    assert ours["idf1"] == 0.0 and ours["idr"] == 0.0 and ours["idp"] is None
    assert ours["counts"]["track_records"] == 0 and ours["counts"]["tentative_ignored"] == 1
