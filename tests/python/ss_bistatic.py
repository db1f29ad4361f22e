"""Textbook filter parts and the report reader for the Stone Soup cross-checks.

Shared by the Stone Soup cross-checks (`test_stonesoup_tracker.py`) and the
independent multi-target baseline (`stonesoup_baseline.py`). The bistatic
measurement model and the report adapters are the `isac` package's
(`isac.stonesoup`, pure Python: written from the paper's appendix app:obs
and each report's own geometry block, nothing from our Rust code).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from scipy.stats import chi2

from stonesoup.hypothesiser.probability import PDAHypothesiser
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import ExtendedKalmanPredictor
from stonesoup.updater.kalman import ExtendedKalmanUpdater

from isac.stonesoup import (  # noqa: F401  (re-exported for the checks)
    EPOCH,
    FROM_SS,
    TO_SS,
    Bistatic,
    detections_of,
    model_for,
    vec,
    when,
)

#: The paper preset's association constants: P_D, clutter density, gate
#: (also P_G = chi2_4(gate)).
PD = 0.8
CLUTTER = 1e-4
GATE = 20.0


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
