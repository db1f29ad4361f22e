"""Stone Soup adapters: our detection reports as Stone Soup `Detection`s
with a bistatic measurement model, and Stone Soup tracks back into our
track records for `isac.score`.

    import isac, isac.stonesoup as iss
    run = isac.run("paper-3uav", seed=1)
    feed = iss.feed(run.reports, sigmas=iss.PAPER_SIGMAS)   # a Stone Soup detector
    tracker = MultiTargetMixtureTracker(detector=feed, ...)
    records = iss.track_records(tracker, run.reports)
    isac.score("paper-3uav", run.truth, records, run.reports)

The model is written from the paper's appendix app:obs (total range, range
rate, cone-angle azimuth and elevation of the gNB array) and each report's
own geometry block; nothing of it comes from the Rust code, so it doubles as
an independent check of ours. State order: Stone Soup's [x vx y vy z vz]
(`TO_SS` / `FROM_SS` map ours [x y z vx vy vz] to it and back).
"""

from __future__ import annotations

import datetime
import math
from typing import Callable, Iterable, Sequence, Union

import numpy as np

from stonesoup.base import Property
from stonesoup.models.base import ReversibleModel
from stonesoup.models.measurement.nonlinear import NonLinearGaussianMeasurement
from stonesoup.types.angle import Bearing, Elevation
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.detection import Detection
from stonesoup.types.update import Update

#: Stone Soup order [x vx y vy z vz] from ours [x y z vx vy vz], and back.
TO_SS = [0, 3, 1, 4, 2, 5]
FROM_SS = [0, 2, 4, 1, 3, 5]
#: Sensor time zero as a Stone Soup timestamp.
EPOCH = datetime.datetime(2026, 1, 1)
#: The paper's measurement sigmas (Table params): range m, range rate m/s,
#: azimuth rad, elevation rad.
PAPER_SIGMAS = (6.0, 0.89, math.radians(6.0), math.radians(9.3))

Sigmas = Union[Sequence[float], Callable[[dict], Sequence[float]]]


def when(t: float) -> datetime.datetime:
    """Sensor time `t` (s) as a timestamp."""
    return EPOCH + datetime.timedelta(seconds=t)


def vec(d: dict) -> np.ndarray:
    """An ENU `{x, y, z}` dict as an array."""
    return np.array([d["x"], d["y"], d["z"]], dtype=float)


class Bistatic(NonLinearGaussianMeasurement, ReversibleModel):
    """Our `Bistatic3d` (paper appendix app:obs) as a Stone Soup model:
    measurement (total range m, range rate m/s, azimuth, elevation).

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


def report_sigmas(report: dict) -> tuple[float, float, float, float]:
    """The detector's characterized sigmas that a report carries in its
    operating data (range m, range rate m/s, azimuth rad, elevation rad)."""
    s = report["operating"]["sigmas"]
    return (s["range_m"], s["range_rate_mps"], math.radians(s["azimuth_deg"]),
            math.radians(s["elevation_deg"]))


def model_for(report: dict, sigmas: Sigmas = PAPER_SIGMAS) -> Bistatic:
    """The model of one report: its geometry, `R = diag(sigmas^2)` with
    sigmas (range m, range rate m/s, azimuth rad, elevation rad), or a
    function of the report giving them (`report_sigmas`)."""
    sig = sigmas(report) if callable(sigmas) else sigmas
    g = report["geometry"]
    return Bistatic(
        ndim_state=6,
        mapping=(0, 1, 2, 3, 4, 5),
        noise_covar=CovarianceMatrix(np.diag(np.square(sig))),
        gnb=vec(g["gnb_m"]),
        ue=vec(g["ue_m"]),
        column_axis=vec(g["array"]["column_axis"]),
        row_axis=vec(g["array"]["row_axis"]),
        boresight=vec(g["array"]["boresight"]),
    )


def detections_of(report: dict, model: Bistatic = None, sigmas: Sigmas = PAPER_SIGMAS) -> list:
    """The report's detections as Stone Soup detections, in report order
    (`metadata["snr_db"]` their S/N); `model` by default `model_for(report, sigmas)`."""
    model = model_for(report, sigmas) if model is None else model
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


def feed(reports: Iterable[dict], sigmas: Sigmas = PAPER_SIGMAS):
    """The reports as a Stone Soup detector feed: `(timestamp, set of
    detections)` per report, in order (a tracker's `detector`)."""
    return ((when(r["t"]), set(detections_of(r, sigmas=sigmas))) for r in reports)


def last_snr_db(track) -> float:
    """S/N of the detection that carried the track's latest update (the most
    probable one of a PDA / JPDA update), as our records carry it."""
    for state in reversed(track.states):
        hyp = getattr(state, "hypothesis", None)
        if hyp is None:
            continue
        singles = list(hyp) if hasattr(hyp, "__iter__") else [hyp]
        best = max((h for h in singles if h), key=lambda h: float(getattr(
            h, "probability", 1.0)), default=None)
        if best is not None:
            return float(best.measurement.metadata["snr_db"])
    return float("nan")


def track_records(steps: Iterable, reports: Sequence[dict]) -> list[dict]:
    """Our track records (tracks.jsonl's schema, all `confirmed`) of a
    Stone Soup tracker's output: `steps` yields `(timestamp, tracks)` per
    report (iterating a Stone Soup tracker does), `reports` the reports fed.
    Ids number the tracks in the order they first appear (1, 2, ...)."""
    ids: dict[int, int] = {}
    records = []
    times = {when(r["t"]): r["t"] for r in reports}
    for stamp, tracks in steps:
        for track in sorted(tracks, key=lambda tr: tr.states[0].timestamp):
            tid = ids.setdefault(id(track), len(ids) + 1)
            state = track.state
            x = np.asarray(state.state_vector, dtype=float).ravel()[FROM_SS]
            c = np.asarray(state.covar, dtype=float)[np.ix_(FROM_SS, FROM_SS)]
            records.append({
                "t": times[stamp], "id": tid, "state": x.tolist(),
                "covariance": c.tolist(), "status": "confirmed",
                "coasted": not isinstance(state, Update),
                "altitude_source": "measured",
                "last_snr_db": last_snr_db(track),
            })
    return records
