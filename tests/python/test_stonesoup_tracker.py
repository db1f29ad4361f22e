"""Our tracker against Stone Soup's EKF + PDA and JPDA on our own recorded detections.

`isac run` records deterministic runs (the exact channel, seed 1) with the
paper preset reduced to the textbook filter: constant sigmas, Joseph form,
no altitude floor, no echo-strength fingerprint, no notch model. Stone Soup
then tracks the same `detections.jsonl` with

* our bistatic measurement model written as a Stone Soup
  `NonLinearGaussianMeasurement` (`ss_bistatic.Bistatic`: total range,
  range rate, cone-angle azimuth, elevation; analytic Jacobian; angles as
  `Bearing` / `Elevation` so residuals wrap), built from each report's own
  geometry;
* Stone Soup's `ConstantVelocity` per axis (the same continuous
  white-acceleration model), `ExtendedKalmanPredictor` /
  `ExtendedKalmanUpdater(use_joseph_cov=True)`;
* `PDAHypothesiser` (P_D 0.8, clutter density 1e-4, P_G = chi2_4(20), which
  is also its gate) with `PDA` or `JPDA`, the posterior reduced with
  `gm_reduce_single`.

PDA (one target): Stone Soup starts from our track's birth state and its
posterior at every later CPI must equal the state we published to 1e-6.
JPDA (three UAVs, no birth inhibition, so tentative and confirmed tracks
share gated detections): each CPI, Stone Soup updates the tracks we held at
the CPI before, and every posterior must equal ours to 1e-6. The initiation
and deletion are ours in both; the filter and the association are compared.
"""

from __future__ import annotations

import json
import math

import numpy as np

from stonesoup.dataassociator.probability import JPDA, PDA
from stonesoup.functions import gm_reduce_single
from stonesoup.types.array import CovarianceMatrix, StateVector, StateVectors
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track
from stonesoup.types.update import GaussianStateUpdate

from conftest import REPO
from ss_bistatic import (
    FROM_SS,
    TO_SS,
    detections_of,
    ekf_pda_parts,
    gated_clusters,
    model_for,
    record_run,
    when,
)

SCENARIO = REPO / "scenarios" / "single-target-ideal.toml"
#: The tracker settings of the run (docs/tracker.md, "Stone Soup baseline").
SETTINGS = [
    "tracker.preset=paper",
    "tracker.snr_fingerprint=false",
    "tracker.altitude_variance_floor=false",
    "tracker.joseph=true",
]
SIGMA_ACCEL = 0.5
SIGMAS = (6.0, 0.89, math.radians(6.0), math.radians(9.3))


def filter_parts():
    """Stone Soup's EKF (Joseph form) and PDA hypothesiser at the paper
    preset's values."""
    return ekf_pda_parts(SIGMA_ACCEL, joseph=True)


def reduce(hyps, updater):
    """PDA / JPDA posterior (Stone Soup order): the mixture over hypotheses
    reduced to one Gaussian (`gm_reduce_single`); the prediction when
    nothing was gated."""
    states, weights, detected = [], [], False
    for h in hyps:
        if h:
            states.append(updater.update(h))
            detected = True
        else:
            states.append(h.prediction)
        weights.append(float(h.probability))
    if not detected:
        pred = hyps[0].prediction
        return pred.state_vector, pred.covar, False
    means = StateVectors([s.state_vector for s in states])
    covars = np.stack([np.asarray(s.covar, dtype=float) for s in states], axis=2)
    m, c = gm_reduce_single(means, covars, np.asarray(weights))
    return m, c, True


def ours_state(record: dict) -> np.ndarray:
    return np.array(record["state"], dtype=float)


def test_stone_soup_ekf_pda_matches_ours_on_recorded_detections(isac_bin, tmp_path):
    reports, records = record_run(isac_bin, SCENARIO, tmp_path / "run", SETTINGS)
    by_id: dict[int, list[dict]] = {}
    for r in records:
        by_id.setdefault(r["id"], []).append(r)
    ours = max(by_id.values(), key=len)
    assert len(ours) >= 30, f"the longest track has only {len(ours)} records"
    first = ours[0]
    at = {round(r["t"], 9): r for r in ours}

    _, updater, hypothesiser = filter_parts()
    associator = PDA(hypothesiser=hypothesiser)
    mean0 = np.array(first["state"], dtype=float)[TO_SS]
    cov0 = np.array(first["covariance"], dtype=float)[np.ix_(TO_SS, TO_SS)]
    track = Track([GaussianState(StateVector(mean0), CovarianceMatrix(cov0),
                                 timestamp=when(first["t"]))])
    compared, worst = 0, 0.0
    for report in reports:
        t = report["t"]
        if t <= first["t"] + 1e-9 or round(t, 9) not in at:
            continue
        dets = set(detections_of(report, model_for(report, SIGMAS)))
        hyps = associator.associate([track], dets, when(t))[track]
        m, c, detected = reduce(hyps, updater)
        if detected:
            track.append(GaussianStateUpdate(m, c, hypothesis=hyps, timestamp=when(t)))
        else:
            track.append(hyps[0].prediction)
        ss = np.asarray(track.state.state_vector, dtype=float).ravel()[FROM_SS]
        err = float(np.max(np.abs(ss - ours_state(at[round(t, 9)]))))
        worst = max(worst, err)
        compared += 1
        assert err < 1e-6, f"t = {t:.3f} s: Stone Soup {ss} vs ours {at[round(t, 9)]} (|d| {err:.3g})"
    print(f"Stone Soup EKF+PDA vs ours: {compared} CPIs, max |dx| {worst:.3g}")
    assert compared >= 30


#: The JPDA check: the three-UAV exact-channel scene, the same textbook
#: filter with JPDA, so that several tracks (tentative ones included) share
#: gated detections.
SCENARIO_3UAV = REPO / "scenarios" / "paper-3uav-ideal.toml"
SETTINGS_JPDA = SETTINGS + ["tracker.association=jpda", "tracker.birth_inhibition_gates=0"]


def test_stone_soup_jpda_matches_ours_step_by_step(isac_bin, tmp_path):
    """Each CPI, Stone Soup's JPDA updates the tracks we held at the CPI
    before (their published states and covariances) with this CPI's
    detections; every track we still hold must carry the same posterior to
    1e-6. A step-by-step check, so that the comparison is of the filter and
    the joint association, not of track birth and deletion."""
    reports, records = record_run(isac_bin, SCENARIO_3UAV, tmp_path / "run", SETTINGS_JPDA)
    by_time: dict[float, dict[int, dict]] = {}
    for r in records:
        by_time.setdefault(round(r["t"], 9), {})[r["id"]] = r
    _, updater, hypothesiser = filter_parts()
    associator = JPDA(hypothesiser=hypothesiser)
    pda = PDA(hypothesiser=hypothesiser)
    held: dict[int, dict] = {}
    compared, shared_cpis, not_pda, worst = 0, 0, 0, 0.0
    for report in reports:
        t = round(report["t"], 9)
        now = by_time.get(t, {})
        if held:
            dets = detections_of(report, model_for(report, SIGMAS))
            tracks = {}
            for tid, rec in held.items():
                mean = np.array(rec["state"], dtype=float)[TO_SS]
                cov = np.array(rec["covariance"], dtype=float)[np.ix_(TO_SS, TO_SS)]
                tracks[tid] = Track([GaussianState(StateVector(mean), CovarianceMatrix(cov),
                                                   timestamp=when(rec["t"]))])
            ids = {id(tr): tid for tid, tr in tracks.items()}
            hyps_now = {tr: hypothesiser.hypothesise(tr, set(dets), when(t))
                        for tr in tracks.values()}
            clusters = gated_clusters(list(tracks.values()), hyps_now)
            if any(len(c) > 1 for c in clusters):
                shared_cpis += 1
            for cluster in clusters:
                hyps = associator.associate(cluster, set(dets), when(t))
                for tr in cluster:
                    tid = ids[id(tr)]
                    if tid not in now:
                        continue  # deleted after this update
                    m, _, _ = reduce(hyps[tr], updater)
                    ss = np.asarray(m, dtype=float).ravel()[FROM_SS]
                    err = float(np.max(np.abs(ss - ours_state(now[tid]))))
                    if len(cluster) > 1:
                        alone, _, _ = reduce(pda.associate([tr], set(dets), when(t))[tr], updater)
                        alone = np.asarray(alone, dtype=float).ravel()[FROM_SS]
                        not_pda += int(np.max(np.abs(alone - ss)) > 1e-3)
                    worst = max(worst, err)
                    compared += 1
                    assert err < 1e-6, (
                        f"t = {t:.3f} s, track {tid} (cluster of {len(cluster)}): "
                        f"Stone Soup {ss} vs ours {now[tid]['state']} (|d| {err:.3g})")
        held = now
    print(f"Stone Soup JPDA vs ours: {compared} track updates, {shared_cpis} CPIs with "
          f"tracks sharing gated detections, {not_pda} updates where JPDA moves the "
          f"posterior more than 1 mm from per-track PDA, max |dx| {worst:.3g}")
    assert compared >= 100
    assert shared_cpis >= 10, "too few shared-gate CPIs for the check to test JPDA"
    assert not_pda >= 10, "JPDA hardly differs from PDA here: the check would not see it"


def test_stone_soup_baseline_tracks_the_three_uavs(isac_bin, tmp_path):
    """The independent baseline (`stonesoup_baseline.py`: Stone Soup's own
    initiation, JPDA and deletion) on one recorded run of the exact-channel
    three-UAV scene, with the detector's characterized sigmas from each
    report, scored by `isac.score`: every UAV gets a track, and the Doppler
    notch that the textbook tracker has no model of shows as each target's
    track being lost mid-transit and re-born (our default bridges it)."""
    import stonesoup_baseline as baseline

    run = tmp_path / "run"
    reports, _ = record_run(isac_bin, SCENARIO_3UAV, run, [])
    records = baseline.run_arm(reports, "jpda", sigmas="report", sigma_accel=0.15)
    path = tmp_path / "ss-jpda.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    ss = baseline.score(SCENARIO_3UAV, run, path)
    ours = baseline.score(SCENARIO_3UAV, run, run / "tracks.jsonl")
    for name, target in ss["targets"].items():
        print(f"{name}: Stone Soup coverage {target['coverage']:.3f}, identifiers "
              f"{target['identifiers']}; ours {ours['targets'][name]['coverage']:.3f}, "
              f"{ours['targets'][name]['identifiers']}")
        assert target["coverage"] > 0.4, f"{name}: Stone Soup coverage {target['coverage']}"
    assert ss["identifiers_per_target"] > ours["identifiers_per_target"]
