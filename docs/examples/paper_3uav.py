"""The paper's three-UAV scene from Python: run the chain, plot truth and
tracks, and score a Stone Soup tracker on the same detections with our scorer.

    pip install ./python pandas matplotlib stonesoup
    python docs/examples/paper_3uav.py [--seed 1] [--out DIR]

Writes DIR/overlay.png (truth paths, our confirmed tracks, Stone Soup's) and
prints both trackers' headline metrics, scored by `isac.score` on the same
truth and detections.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import chi2
from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
from stonesoup.deleter.time import UpdateTimeStepsDeleter
from stonesoup.hypothesiser.distance import DistanceHypothesiser
from stonesoup.initiator.simple import MultiMeasurementInitiator
from stonesoup.measures import Mahalanobis
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import ExtendedKalmanPredictor
from stonesoup.tracker.simple import MultiTargetTracker
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.state import GaussianState
from stonesoup.updater.kalman import ExtendedKalmanUpdater

import isac
import isac.stonesoup as iss

#: Gate of the Stone Soup tracker: chi-square with 4 degrees of freedom, 99.9 %.
GATE = float(chi2.ppf(0.999, 4))


def invertible_feed(reports: list[dict], skipped: list):
    """The reports as a Stone Soup feed, without the detections whose angles
    name no direction in front of the array (Stone Soup's initiator cannot
    place them); each one left out is appended to `skipped`."""
    for stamp, dets in iss.feed(reports):
        keep = set()
        for d in dets:
            try:
                d.measurement_model.inverse_function(d)
            except ValueError:
                skipped.append(d)
                continue
            keep.add(d)
        yield stamp, keep


def stone_soup_tracker(reports: list[dict], skipped: list, sigma_accel: float = 0.5):
    """A textbook Stone Soup tracker over our reports: EKF on the bistatic
    model (the paper's sigmas), constant velocity, global nearest neighbour,
    tracks confirmed after 4 updates and deleted after 5 CPIs without one."""
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(sigma_accel ** 2)] * 3)
    predictor = ExtendedKalmanPredictor(transition)
    updater = ExtendedKalmanUpdater(measurement_model=None)
    hypothesiser = DistanceHypothesiser(predictor, updater, measure=Mahalanobis(),
                                        missed_distance=math.sqrt(GATE))
    associator = GNNWith2DAssignment(hypothesiser)
    # Prior for the dimensions a detection does not fix (the velocity), in
    # Stone Soup's order [x vx y vy z vz].
    prior = GaussianState(StateVector(np.zeros(6)),
                          CovarianceMatrix(np.diag([1e4, 9.0, 1e4, 9.0, 1e4, 9.0])))
    initiator = MultiMeasurementInitiator(
        prior_state=prior, deleter=UpdateTimeStepsDeleter(2), data_associator=associator,
        updater=updater, min_points=4)
    return MultiTargetTracker(initiator=initiator, deleter=UpdateTimeStepsDeleter(5),
                              detector=invertible_feed(reports, skipped),
                              data_associator=associator,
                              updater=updater)


def headline(summary: dict) -> str:
    return (f"coverage {100 * summary['coverage']:5.1f} %  IDF1 {summary['idf1']:.3f}  "
            f"GOSPA {summary['gospa']['mean_m']:6.2f} m  "
            f"identifiers/target {summary['identifiers_per_target']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("."))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    scenario = isac.Scenario.load("paper-3uav")
    run = isac.run(scenario, seed=args.seed)
    print(f"{scenario.name}, seed {args.seed}: {len(run.reports)} CPIs, "
          f"{len(run.detections)} detections, {run.tracks['id'].nunique()} track ids")

    skipped: list = []
    records = iss.track_records(stone_soup_tracker(run.reports, skipped), run.reports)
    print(f"Stone Soup: {len(skipped)} of {len(run.detections)} detections left out "
          "(angles outside the array's field of view)")
    ss = isac.score(scenario, run.truth, records, run.reports)
    print(f"ours:       {headline(run.summary)}")
    print(f"Stone Soup: {headline(ss)}")

    fig, ax = plt.subplots(figsize=(7, 6))
    for name, g in run.truth.groupby("target"):
        ax.plot(g["x_m"], g["y_m"], lw=3, alpha=0.4, label=f"truth {name}")
    ours = run.tracks[run.tracks["status"] == "confirmed"]
    ax.scatter(ours["x_m"], ours["y_m"], s=4, c=ours["id"], cmap="tab10", label="ours")
    theirs = np.array([r["state"][:2] for r in records]).reshape(-1, 2)
    ax.scatter(theirs[:, 0], theirs[:, 1], s=4, marker="x", c="k", alpha=0.5,
               label="Stone Soup")
    ax.set_xlabel("east, m")
    ax.set_ylabel("north, m")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{scenario.name} seed {args.seed}")
    path = args.out / "overlay.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"wrote {path} (matplotlib {matplotlib.__version__})")


if __name__ == "__main__":
    main()
