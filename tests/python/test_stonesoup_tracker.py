"""Our tracker against Stone Soup's EKF + PDA on our own recorded detections.

`isac run` records a deterministic single-target run (the exact channel,
seed 1) with the paper preset reduced to the textbook filter: PDA, constant
sigmas, Joseph form, no altitude floor, no echo-strength fingerprint, no
notch model. Stone Soup then tracks the same `detections.jsonl` with

* our bistatic measurement model written as a Stone Soup
  `NonLinearGaussianMeasurement` (total range, range rate, cone-angle
  azimuth, elevation; analytic Jacobian; angles as `Bearing` / `Elevation`
  so residuals wrap), built from each report's own geometry;
* Stone Soup's `ConstantVelocity` per axis (the same continuous
  white-acceleration model), `ExtendedKalmanPredictor` /
  `ExtendedKalmanUpdater(use_joseph_cov=True)`;
* `PDAHypothesiser` (P_D 0.8, clutter density 1e-4, P_G = chi2_4(20), which
  is also its gate) and `PDA`, the posterior reduced with `gm_reduce_single`.

Stone Soup starts from our track's birth state (the initiation is ours;
the filter and the association are what is compared) and its posterior at
every later CPI must equal the state we published to 1e-6.
"""

from __future__ import annotations

import datetime
import json
import math
import subprocess
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from stonesoup.base import Property
from stonesoup.dataassociator.probability import PDA
from stonesoup.functions import gm_reduce_single
from stonesoup.hypothesiser.probability import PDAHypothesiser
from stonesoup.models.measurement.nonlinear import NonLinearGaussianMeasurement
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import ExtendedKalmanPredictor
from stonesoup.types.angle import Bearing, Elevation
from stonesoup.types.array import CovarianceMatrix, StateVector, StateVectors
from stonesoup.types.detection import Detection
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track
from stonesoup.types.update import GaussianStateUpdate
from stonesoup.updater.kalman import ExtendedKalmanUpdater

from conftest import REPO

SCENARIO = REPO / "scenarios" / "single-target-ideal.toml"
#: The tracker settings of the run (docs/tracker.md, "Stone Soup baseline").
SETTINGS = [
    "tracker.preset=paper",
    "tracker.snr_fingerprint=false",
    "tracker.altitude_variance_floor=false",
    "tracker.joseph=true",
]
PD = 0.8
CLUTTER = 1e-4
GATE = 20.0
SIGMA_ACCEL = 0.5
SIGMAS = (6.0, 0.89, math.radians(6.0), math.radians(9.3))
#: Stone Soup order [x vx y vy z vz] from ours [x y z vx vy vz], and back.
TO_SS = [0, 3, 1, 4, 2, 5]
FROM_SS = [0, 2, 4, 1, 3, 5]
EPOCH = datetime.datetime(2026, 1, 1)


def vec(d: dict) -> np.ndarray:
    return np.array([d["x"], d["y"], d["z"]], dtype=float)


class Bistatic(NonLinearGaussianMeasurement):
    """Our `Bistatic3d` (paper appendix app:obs) as a Stone Soup model."""

    gnb: np.ndarray = Property(doc="gNB array phase centre, ENU m")
    ue: np.ndarray = Property(doc="UE position, ENU m")
    column_axis: np.ndarray = Property(doc="array column (azimuth) axis")
    row_axis: np.ndarray = Property(doc="array row (elevation) axis")

    @property
    def ndim_meas(self) -> int:
        return 4

    def _split(self, state):
        x = np.asarray(state.state_vector if hasattr(state, "state_vector") else state,
                       dtype=float).ravel()
        ours = x[FROM_SS]
        return ours[:3], ours[3:]

    def function(self, state, noise=False, **kwargs):
        p, v = self._split(state)
        dg, du = p - self.gnb, p - self.ue
        rg, ru = np.linalg.norm(dg), np.linalg.norm(du)
        ug, uu = dg / rg, du / ru
        return StateVector([
            rg + ru,
            float(v @ (ug + uu)),
            Bearing(math.asin(float(dg @ self.column_axis) / rg)),
            Elevation(math.asin(float(dg @ self.row_axis) / rg)),
        ])

    def jacobian(self, state, **kwargs):
        p, v = self._split(state)
        dg, du = p - self.gnb, p - self.ue
        rg, ru = np.linalg.norm(dg), np.linalg.norm(du)
        ug, uu = dg / rg, du / ru
        rows = np.zeros((4, 6))
        rows[0, :3] = ug + uu
        rows[1, :3] = (v - ug * (v @ ug)) / rg + (v - uu * (v @ uu)) / ru
        rows[1, 3:] = ug + uu
        for r, axis in ((2, self.column_axis), (3, self.row_axis)):
            s = float(dg @ axis) / rg
            rows[r, :3] = (axis - ug * s) / rg / math.sqrt(1.0 - s * s)
        return rows[:, TO_SS]


def model_for(report: dict) -> Bistatic:
    g = report["geometry"]
    return Bistatic(
        ndim_state=6,
        mapping=(0, 1, 2, 3, 4, 5),
        noise_covar=CovarianceMatrix(np.diag(np.square(SIGMAS))),
        gnb=vec(g["gnb_m"]),
        ue=vec(g["ue_m"]),
        column_axis=vec(g["array"]["column_axis"]),
        row_axis=vec(g["array"]["row_axis"]),
    )


def detections_of(report: dict, model: Bistatic, when) -> set:
    baseline = float(np.linalg.norm(model.gnb - model.ue))
    out = set()
    for d in report["detections"]:
        z = StateVector([
            d["excess_range_m"] + baseline,
            d["range_rate_mps"],
            Bearing(math.radians(d["azimuth_deg"])),
            Elevation(math.radians(d["elevation_deg"])),
        ])
        out.add(Detection(z, timestamp=when, measurement_model=model))
    return out


def record_run(isac_bin: Path, out: Path) -> tuple[list[dict], list[dict]]:
    cmd = [str(isac_bin), "run", str(SCENARIO), "--seed", "1", "--out", str(out),
           "--c2", "none"]
    for s in SETTINGS:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    reports = [json.loads(l) for l in (out / "detections.jsonl").read_text().splitlines() if l]
    tracks = [json.loads(l) for l in (out / "tracks.jsonl").read_text().splitlines() if l]
    return reports, tracks


def test_stone_soup_ekf_pda_matches_ours_on_recorded_detections(isac_bin, tmp_path):
    reports, records = record_run(isac_bin, tmp_path / "run")
    by_id: dict[int, list[dict]] = {}
    for r in records:
        by_id.setdefault(r["id"], []).append(r)
    ours = max(by_id.values(), key=len)
    assert len(ours) >= 30, f"the longest track has only {len(ours)} records"
    first = ours[0]
    at = {round(r["t"], 9): r for r in ours}

    transition = CombinedLinearGaussianTransitionModel(
        [ConstantVelocity(SIGMA_ACCEL ** 2)] * 3)
    predictor = ExtendedKalmanPredictor(transition)
    updater = ExtendedKalmanUpdater(measurement_model=None, use_joseph_cov=True)
    hypothesiser = PDAHypothesiser(
        predictor=predictor,
        updater=updater,
        clutter_spatial_density=CLUTTER,
        prob_detect=PD,
        prob_gate=float(chi2.cdf(GATE, 4)),
    )
    associator = PDA(hypothesiser=hypothesiser)

    when = lambda t: EPOCH + datetime.timedelta(seconds=t)  # noqa: E731
    mean0 = np.array(first["state"], dtype=float)[TO_SS]
    cov0 = np.array(first["covariance"], dtype=float)[np.ix_(TO_SS, TO_SS)]
    track = Track([GaussianState(StateVector(mean0), CovarianceMatrix(cov0),
                                 timestamp=when(first["t"]))])
    compared, worst = 0, 0.0
    for report in reports:
        t = report["t"]
        if t <= first["t"] + 1e-9 or round(t, 9) not in at:
            continue
        model = model_for(report)
        dets = detections_of(report, model, when(t))
        hyps = associator.associate([track], dets, when(t))[track]
        states, weights, detected = [], [], False
        for h in hyps:
            if h:
                states.append(updater.update(h))
                detected = True
            else:
                states.append(h.prediction)
            weights.append(float(h.probability))
        if detected:
            means = StateVectors([s.state_vector for s in states])
            covars = np.stack([np.asarray(s.covar, dtype=float) for s in states], axis=2)
            m, c = gm_reduce_single(means, covars, np.asarray(weights))
            track.append(GaussianStateUpdate(m, c, hypothesis=hyps, timestamp=when(t)))
        else:
            track.append(hyps[0].prediction)
        ss = np.asarray(track.state.state_vector, dtype=float).ravel()[FROM_SS]
        ours_state = np.array(at[round(t, 9)]["state"], dtype=float)
        err = float(np.max(np.abs(ss - ours_state)))
        worst = max(worst, err)
        compared += 1
        assert err < 1e-6, f"t = {t:.3f} s: Stone Soup {ss} vs ours {ours_state} (|d| {err:.3g})"
    print(f"Stone Soup EKF+PDA vs ours: {compared} CPIs, max |dx| {worst:.3g}")
    assert compared >= 30
