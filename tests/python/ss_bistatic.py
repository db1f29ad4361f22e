"""Our bistatic measurement model, report reader and textbook filter parts, written for Stone Soup.

Shared by the Stone Soup cross-checks (`test_stonesoup_tracker.py`) and the
independent multi-target baseline (`stonesoup_baseline.py`). Nothing here
comes from our Rust code: the model is written from the paper's appendix
app:obs (total range, range rate, cone-angle azimuth and elevation of the
gNB array) and each report's own geometry block.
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
from stonesoup.hypothesiser.probability import PDAHypothesiser
from stonesoup.models.base import ReversibleModel
from stonesoup.models.measurement.nonlinear import NonLinearGaussianMeasurement
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import ExtendedKalmanPredictor
from stonesoup.types.angle import Bearing, Elevation
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.detection import Detection
from stonesoup.updater.kalman import ExtendedKalmanUpdater

#: Stone Soup order [x vx y vy z vz] from ours [x y z vx vy vz], and back.
TO_SS = [0, 3, 1, 4, 2, 5]
FROM_SS = [0, 2, 4, 1, 3, 5]
#: The paper preset's association constants: P_D, clutter density, gate
#: (also P_G = chi2_4(gate)).
PD = 0.8
CLUTTER = 1e-4
GATE = 20.0
#: Sensor time zero as a Stone Soup timestamp.
EPOCH = datetime.datetime(2026, 1, 1)


def when(t: float) -> datetime.datetime:
    """Sensor time `t` (s) as a timestamp."""
    return EPOCH + datetime.timedelta(seconds=t)


def vec(d: dict) -> np.ndarray:
    return np.array([d["x"], d["y"], d["z"]], dtype=float)


class Bistatic(NonLinearGaussianMeasurement, ReversibleModel):
    """Our `Bistatic3d` (paper appendix app:obs) as a Stone Soup model.

    The inverse places the target on the gNB ray of the measured angles at
    the total range (the bistatic ellipsoid), with zero velocity: what an
    initiator needs for a position-only first guess.
    """

    gnb: np.ndarray = Property(doc="gNB array phase centre, ENU m")
    ue: np.ndarray = Property(doc="UE position, ENU m")
    column_axis: np.ndarray = Property(doc="array column (azimuth) axis")
    row_axis: np.ndarray = Property(doc="array row (elevation) axis")
    boresight: np.ndarray = Property(default=None, doc="array boresight (for the inverse)")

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
        z = StateVector([
            rg + ru,
            float(v @ (ug + uu)),
            Bearing(math.asin(float(dg @ self.column_axis) / rg)),
            Elevation(math.asin(float(dg @ self.row_axis) / rg)),
        ])
        if noise is True:
            z = z + self.rvs(num_samples=1, **kwargs)
        return z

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

    def inverse_function(self, detection, **kwargs):
        z = np.asarray(detection.state_vector, dtype=float).ravel()
        total, sa, se = z[0], math.sin(z[2]), math.sin(z[3])
        rest = 1.0 - sa * sa - se * se
        if not rest > 0.0:
            raise ValueError(f"azimuth {z[2]:.4f} rad and elevation {z[3]:.4f} rad "
                             "name no direction in front of the array")
        along = math.sqrt(rest)
        u = sa * self.column_axis + se * self.row_axis + along * self.boresight
        b = self.gnb - self.ue
        # |r u + b| = total - r  =>  r = (total^2 - |b|^2) / (2 (total + u . b))
        den = 2.0 * (total + float(u @ b))
        if not (total > math.sqrt(float(b @ b)) and den > 0.0):
            raise ValueError(f"total range {total:.3f} m is not beyond the baseline")
        r = (total * total - float(b @ b)) / den
        p = self.gnb + r * u
        ours = np.concatenate([p, np.zeros(3)])
        return StateVector(ours[TO_SS])


def model_for(report: dict, sigmas) -> Bistatic:
    """The model of one report: its geometry, `R = diag(sigmas^2)` with
    sigmas (range m, range rate m/s, azimuth rad, elevation rad)."""
    g = report["geometry"]
    return Bistatic(
        ndim_state=6,
        mapping=(0, 1, 2, 3, 4, 5),
        noise_covar=CovarianceMatrix(np.diag(np.square(sigmas))),
        gnb=vec(g["gnb_m"]),
        ue=vec(g["ue_m"]),
        column_axis=vec(g["array"]["column_axis"]),
        row_axis=vec(g["array"]["row_axis"]),
        boresight=vec(g["array"]["boresight"]),
    )


def detections_of(report: dict, model: Bistatic) -> list:
    """The report's detections as Stone Soup detections, in report order."""
    baseline = float(np.linalg.norm(model.gnb - model.ue))
    out = []
    for d in report["detections"]:
        z = StateVector([
            d["excess_range_m"] + baseline,
            d["range_rate_mps"],
            Bearing(math.radians(d["azimuth_deg"])),
            Elevation(math.radians(d["elevation_deg"])),
        ])
        out.append(Detection(z, timestamp=when(report["t"]), measurement_model=model,
                             metadata={"snr_db": d["snr_db"]}))
    return out


def read_jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line]


def record_run(isac_bin: Path, scenario: Path, out: Path, settings: list[str],
               seed: int = 1) -> tuple[list[dict], list[dict]]:
    """`isac run` one seed; its reports and track records."""
    cmd = [str(isac_bin), "run", str(scenario), "--seed", str(seed), "--out", str(out),
           "--c2", "none"]
    for s in settings:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600,
                          cwd=Path(__file__).resolve().parents[2])
    assert proc.returncode == 0, proc.stderr
    return read_jsonl(out / "detections.jsonl"), read_jsonl(out / "tracks.jsonl")


def ekf_pda_parts(sigma_accel: float, joseph: bool = False):
    """Stone Soup's EKF predictor (`ConstantVelocity` per axis, q =
    sigma_accel^2), EKF updater and PDA hypothesiser at the paper preset's
    P_D, clutter density and gate."""
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(sigma_accel ** 2)] * 3)
    predictor = ExtendedKalmanPredictor(transition)
    updater = ExtendedKalmanUpdater(measurement_model=None, use_joseph_cov=joseph)
    hypothesiser = PDAHypothesiser(
        predictor=predictor,
        updater=updater,
        clutter_spatial_density=CLUTTER,
        prob_detect=PD,
        prob_gate=float(chi2.cdf(GATE, 4)),
    )
    return predictor, updater, hypothesiser


def gated_clusters(tracks: list, hyps: dict) -> list[list]:
    """Tracks linked through shared gated detections (`hyps`: track ->
    its hypotheses). JPDA factorises over them exactly, and Stone Soup's JPDA
    enumerates every track jointly, which is exponential in the scene's
    track count; run it per cluster instead."""
    gated = [{id(h.measurement) for h in hyps[tr] if h} for tr in tracks]
    parent = list(range(len(tracks)))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(len(tracks)):
        for j in range(i):
            if gated[i] & gated[j]:
                parent[root(i)] = root(j)
    groups: dict[int, list] = {}
    for i, tr in enumerate(tracks):
        groups.setdefault(root(i), []).append(tr)
    return list(groups.values())
