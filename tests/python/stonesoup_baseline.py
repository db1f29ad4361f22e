"""An independent multi-target baseline: Stone Soup's own tracker on our detections.

    python3 tests/python/stonesoup_baseline.py CAMPAIGN_DIR [--scenario S]

CAMPAIGN_DIR is an `isac campaign` directory (`seeds/N/` with
`detections.jsonl`, `truth.csv`, `tracks.jsonl`; optionally the replay arm
in `vs/seeds/N/`). For every seed, Stone Soup tracks the recorded
detections end to end, with its own initiation and deletion:

* `ss-pda` / `ss-jpda`: `MultiTargetMixtureTracker` with the EKF
  (`ss_bistatic.Bistatic`, the paper's Table params sigmas 6 m,
  0.89 m/s, 6 deg, 9.3 deg; `ConstantVelocity` sigma_a 0.5 m/s^2),
  `PDAHypothesiser` (P_D 0.8, clutter 1e-4, P_G = chi2_4(20)) and `PDA`
  or `JPDA` (JPDA per cluster of tracks sharing gated detections, which is
  exact and keeps Stone Soup's joint enumeration small);
* birth: `MultiMeasurementInitiator` (a GNN holding tracker on the
  detections no track explains better than a miss, gate chi2 20, confirmed
  at 4 updates, dropped after 2 misses: the paper's 4-of-5 rule), each
  holding track started at the detection's position on its bistatic
  ellipsoid with the range and angle sigmas mapped through the Jacobian,
  and the velocity from a 3 m/s isotropic prior conditioned on the range
  rate;
* deletion: `UpdateTimeStepsDeleter` after 5 CPIs without an update (the
  paper's coast limit).

The detections reach Stone Soup and its tracks come back through the
`isac` package (`isac.stonesoup`: the bistatic model, the report feed and
the track records). Both Stone Soup arms and our own tracks
(`seeds/N/tracks.jsonl`, and the `vs` arm when present) are scored by the
same scorer (`isac.score`, what `isac score` runs) on the same truth, and the paired per-seed differences against our tracker are
printed (mean, sd, sign-flip p-value over the seeds), as JSON with `--json`.
Only confirmed tracks are scored.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np

from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
from stonesoup.dataassociator.probability import JPDA, PDA
from stonesoup.deleter.time import UpdateTimeStepsDeleter
from stonesoup.hypothesiser.distance import DistanceHypothesiser
from stonesoup.initiator.base import Initiator
from stonesoup.initiator.simple import MultiMeasurementInitiator
from stonesoup.measures import Mahalanobis
from stonesoup.tracker.simple import MultiTargetMixtureTracker
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.hypothesis import SingleHypothesis
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track
from stonesoup.types.update import GaussianStateUpdate

import isac
import isac.stonesoup as iss

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ss_bistatic import (  # noqa: E402
    FROM_SS,
    GATE,
    TO_SS,
    ekf_pda_parts,
    gated_clusters,
    read_jsonl,
)

REPO = Path(__file__).resolve().parents[2]
SIGMA_ACCEL = 0.5
SIGMAS = iss.PAPER_SIGMAS
BIRTH_VELOCITY_SIGMA = 3.0
CONFIRM_UPDATES = 4
HOLD_MISSES = 2
DELETE_MISSES = 5


class BistaticInitiator(Initiator):
    """One holding track per detection: position on the bistatic ellipsoid
    from the inverse model, its covariance `J^-1 R J^-T` over (range, az,
    el), velocity N(0, sigma_v^2 I) conditioned on the range rate."""

    velocity_sigma: float = BIRTH_VELOCITY_SIGMA
    #: Detections that start no track: angles naming no direction in front
    #: of the array, or a position Jacobian too ill-conditioned to invert.
    skipped: int = 0

    def initiate(self, detections, timestamp, **kwargs):
        tracks = set()
        for det in detections:
            model = det.measurement_model
            try:
                x = np.asarray(model.inverse_function(det), dtype=float).ravel()[FROM_SS]
            except ValueError:
                self.skipped += 1
                continue
            p = x[:3]
            jac = np.asarray(model.jacobian(GaussianState(StateVector(x[TO_SS]),
                                                          np.eye(6))), dtype=float)
            jac = jac[:, FROM_SS]  # columns back to [x y z vx vy vz]
            jp = jac[[0, 2, 3], :3]
            if np.linalg.cond(jp) > 1e8:
                self.skipped += 1
                continue
            r = np.asarray(model.covar(), dtype=float)
            rp = r[np.ix_([0, 2, 3], [0, 2, 3])]
            jinv = np.linalg.inv(jp)
            pp = jinv @ rp @ jinv.T
            g = (p - model.gnb) / np.linalg.norm(p - model.gnb) + \
                (p - model.ue) / np.linalg.norm(p - model.ue)
            pv0 = self.velocity_sigma ** 2 * np.eye(3)
            s = float(g @ pv0 @ g) + r[1, 1]
            k = pv0 @ g / s
            rr = float(np.asarray(det.state_vector, dtype=float).ravel()[1])
            v = k * rr
            pv = pv0 - np.outer(k, g @ pv0)
            mean = np.concatenate([p, v])
            cov = np.zeros((6, 6))
            cov[:3, :3], cov[3:, 3:] = pp, pv
            tracks.add(Track([GaussianStateUpdate(
                StateVector(mean[TO_SS]),
                CovarianceMatrix(cov[np.ix_(TO_SS, TO_SS)]),
                hypothesis=SingleHypothesis(None, det),
                timestamp=det.timestamp)]))
        return tracks


class ClusteredJPDA(JPDA):
    """Stone Soup's JPDA, run per cluster of tracks linked by shared gated
    detections (the joint events factorise over clusters, so the marginals
    are the same; the enumeration is over each cluster's tracks only)."""

    def associate(self, tracks, detections, timestamp, **kwargs):
        tracks = list(tracks)
        hyps = self.generate_hypotheses(tracks, detections, timestamp, **kwargs)
        out = {}
        for members in gated_clusters(tracks, hyps):
            out.update(super().associate(set(members), detections, timestamp, **kwargs))
        return out


def build_tracker(reports: list[dict], kind: str, sigmas: str = "paper",
                  sigma_accel: float = SIGMA_ACCEL) -> MultiTargetMixtureTracker:
    """Stone Soup's tracker over the reports; `sigmas` "paper" (Table
    params) or "report" (each report's characterized sigmas)."""
    predictor, updater, hypothesiser = ekf_pda_parts(sigma_accel)
    associator = ClusteredJPDA(hypothesiser=hypothesiser) if kind == "jpda" \
        else PDA(hypothesiser=hypothesiser)
    holding = GNNWith2DAssignment(DistanceHypothesiser(
        predictor, updater, measure=Mahalanobis(), missed_distance=math.sqrt(GATE)))
    initiator = MultiMeasurementInitiator(
        prior_state=GaussianState(StateVector(np.zeros(6)), CovarianceMatrix(np.eye(6))),
        deleter=UpdateTimeStepsDeleter(HOLD_MISSES),
        data_associator=holding,
        updater=updater,
        min_points=CONFIRM_UPDATES,
        initiator=BistaticInitiator(),
    )
    feed = iss.feed(reports, SIGMAS if sigmas == "paper" else iss.report_sigmas)
    return MultiTargetMixtureTracker(
        initiator=initiator,
        deleter=UpdateTimeStepsDeleter(DELETE_MISSES),
        detector=feed,
        data_associator=associator,
        updater=updater,
    )


def run_arm(reports: list[dict], kind: str, **options) -> list[dict]:
    """Track records (our tracks.jsonl schema) of one Stone Soup arm."""
    return iss.track_records(build_tracker(reports, kind, **options), reports)


def score(scenario, run: Path, tracks) -> dict:
    """`isac.score` of `tracks` (records, or a tracks.jsonl path) against the
    run's truth and detections (what `isac score --detections` computes)."""
    recorded = isac.open_run(run)
    if isinstance(tracks, Path):
        tracks = read_jsonl(tracks)
    return isac.score(scenario, recorded.truth, tracks, recorded.reports)


METRICS = {
    "coverage %": lambda s: 100.0 * s["coverage"],
    "IDF1": lambda s: s["idf1"],
    "identifiers/target": lambda s: s["identifiers_per_target"],
    "swaps/run": lambda s: s["track_quality"]["swaps"],
    "GOSPA m": lambda s: s["gospa"]["mean_m"],
    "horizontal RMSE m": lambda s: s["horizontal_rmse_m"],
}


def sign_flip_p(d: np.ndarray) -> float:
    """Exact two-sided paired sign-flip (permutation) p-value of mean(d)."""
    d = np.asarray(d, dtype=float)
    if not np.any(d):
        return 1.0
    observed = abs(d.mean())
    hits = sum(abs((d * np.array(signs)).mean()) >= observed - 1e-12
               for signs in itertools.product((1.0, -1.0), repeat=len(d)))
    return hits / 2 ** len(d)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign", type=Path)
    ap.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "paper-3uav.toml")
    ap.add_argument("--out", type=Path, help="where the Stone Soup tracks go "
                    "[default: CAMPAIGN/stonesoup]")
    ap.add_argument("--sigmas", choices=("paper", "report"), default="paper",
                    help="Stone Soup's R: the paper's Table params sigmas, or each "
                    "report's characterized sigmas")
    ap.add_argument("--sigma-accel", type=float, default=SIGMA_ACCEL,
                    help="Stone Soup's process noise, m/s^2 [default: the paper's 0.5]")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = args.out or args.campaign / "stonesoup"
    seeds = sorted((p for p in (args.campaign / "seeds").iterdir() if p.is_dir()),
                   key=lambda p: int(p.name))
    if not seeds:
        raise SystemExit(f"{args.campaign}/seeds: no seed directories")
    arms: dict[str, list[dict]] = {"ours": [], "ours-vs": [], "ss-pda": [], "ss-jpda": []}
    scenario = isac.Scenario.load(args.scenario)
    for run in seeds:
        reports = read_jsonl(run / "detections.jsonl")
        arms["ours"].append(score(scenario, run, run / "tracks.jsonl"))
        vs = args.campaign / "vs" / "seeds" / run.name
        if (vs / "tracks.jsonl").is_file():
            arms["ours-vs"].append(score(scenario, run, vs / "tracks.jsonl"))
        for kind in ("pda", "jpda"):
            path = out / run.name / f"ss-{kind}.jsonl"
            path.parent.mkdir(parents=True, exist_ok=True)
            with path.open("w") as f:
                for rec in run_arm(reports, kind, sigmas=args.sigmas,
                                   sigma_accel=args.sigma_accel):
                    f.write(json.dumps(rec) + "\n")
            arms[f"ss-{kind}"].append(score(scenario, run, path))
        print(f"seed {run.name}: scored", file=sys.stderr)
    arms = {k: v for k, v in arms.items() if len(v) == len(seeds)}
    table = {}
    for name, f in METRICS.items():
        row = {arm: [f(s) for s in scores] for arm, scores in arms.items()}
        table[name] = {
            arm: {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1))}
            for arm, v in row.items()
        }
        for arm in ("ss-pda", "ss-jpda", "ours-vs"):
            if arm in row:
                d = np.array(row[arm]) - np.array(row["ours"])
                table[name][arm]["minus_ours"] = float(d.mean())
                table[name][arm]["p"] = sign_flip_p(d)
        d = np.array(row["ss-jpda"]) - np.array(row["ss-pda"])
        table[name]["ss-jpda"]["minus_ss_pda"] = float(d.mean())
        table[name]["ss-jpda"]["p_ss_pda"] = sign_flip_p(d)
        if "ours-vs" in row:
            for arm in ("ss-pda", "ss-jpda"):
                d = np.array(row["ours-vs"]) - np.array(row[arm])
                table[name][arm]["vs_minus_this"] = float(d.mean())
                table[name][arm]["p_vs"] = sign_flip_p(d)
    if args.json:
        print(json.dumps({"seeds": len(seeds), "metrics": table}, indent=2))
        return
    names = list(arms)
    print(f"{len(seeds)} seeds of {args.campaign}; Stone Soup with the {args.sigmas} "
          f"sigmas, sigma_a {args.sigma_accel} m/s^2; paired on the same detections "
          f"(sign-flip p over the seeds)")
    print(f"{'metric':<20}" + "".join(f"{n:>16}" for n in names)
          + f"{'ss-jpda - ours':>16}{'p':>7}{'ss-jpda - ss-pda':>18}{'p':>7}")
    for name, row in table.items():
        cells = "".join(f"{row[n]['mean']:>10.3f} ±{row[n]['sd']:>5.2f}" for n in names)
        j = row["ss-jpda"]
        print(f"{name:<20}{cells}{j['minus_ours']:>16.3f}{j['p']:>7.3f}"
              f"{j['minus_ss_pda']:>18.3f}{j['p_ss_pda']:>7.3f}")


if __name__ == "__main__":
    main()
