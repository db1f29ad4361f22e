"""GOSPA: our `isac score` against Stone Soup's GOSPAMetric.

Stone Soup (`stonesoup.metricgenerator.ospametric.GOSPAMetric`, alpha = 2)
returns per frame `distance` in metres and the three components as p-th
powers: `localisation = sum d^p` over pairs at `d < c`, `missed` and `false`
= `c^p / 2` times the counts. Our docs define each component as the p-th
root per frame, then the mean over frames (docs/metrics.md, "Set level"), so
the reference takes the root of each Stone Soup component per frame before
averaging. Positions go in as the full 3-D state and Stone Soup measures
them with `Euclidean(mapping=(0, 1))`, i.e. horizontally.
"""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest
from conftest import GOSPA_C_M, GOSPA_P, Run, Track, Truth, crowded_run
from stonesoup.measures import Euclidean
from stonesoup.metricgenerator.ospametric import GOSPAMetric
from stonesoup.types.array import StateVector
from stonesoup.types.state import State

EPOCH = dt.datetime(2024, 1, 1)
HALF_CP = GOSPA_C_M**GOSPA_P / 2.0


def stonesoup_gospa(run: Run) -> dict[str, float]:
    """Mean per-frame GOSPA and rooted components, by Stone Soup."""
    metric = GOSPAMetric(p=GOSPA_P, c=GOSPA_C_M, measure=Euclidean(mapping=(0, 1)))
    rows = []
    for t, truths, tracks in run.frames():
        stamp = EPOCH + dt.timedelta(seconds=t)
        x = [State(StateVector([*s.pos]), timestamp=stamp) for s in truths]
        y = [State(StateVector([*r.pos]), timestamp=stamp) for r in tracks]
        single, _ = metric.compute_gospa_metric(y, x)
        v = single.value
        root = lambda a: float(a) ** (1.0 / GOSPA_P)  # noqa: E731
        rows.append(
            (
                float(v["distance"]),
                root(v["localisation"]),
                root(v["missed"]),
                root(v["false"]),
                float(v["false"]) / HALF_CP,
                float(v["missed"]) / HALF_CP,
            )
        )
    mean = np.mean(np.array(rows), axis=0)
    keys = ["mean_m", "localisation_m", "missed_m", "false_m", "false_tracks_per_frame", "missed_targets_per_frame"]
    return dict(zip(keys, map(float, mean)))


def assert_gospa_matches(ours: dict, ref: dict, tol: float = 1e-9) -> None:
    for key, want in ref.items():
        got = ours["gospa"][key]
        assert got is not None, f"gospa.{key} is null"
        assert math.isclose(got, want, rel_tol=tol, abs_tol=tol), f"gospa.{key}: isac {got!r} vs Stone Soup {want!r}"


@pytest.mark.parametrize("seed", range(12))
def test_random_crowded_scenes_match_stone_soup(score, seed):
    run = crowded_run(seed)
    ours = score(run)
    assert ours["counts"]["frames"] == len(run.frames())
    assert ours["counts"]["track_records"] == len(run.scored_tracks())
    assert ours["counts"]["tentative_ignored"] == len(run.tracks) - len(run.scored_tracks())
    ref = stonesoup_gospa(run)
    # The scenes exercise every component (not a vacuous match).
    assert ref["localisation_m"] > 0 and ref["missed_m"] > 0 and ref["false_m"] > 0
    assert_gospa_matches(ours, ref)


def test_hand_built_frames(score):
    """Closed forms, checked against both implementations.

    t=0: truth at the origin, a track 3-4-5 away (120 m higher) and a false
         track 500 m off: loc 5, false sqrt(200), total sqrt(25 + 200) = 15.
    t=1: truth with no track: missed sqrt(200), total sqrt(200).
    t=2: a track exactly at d = c = 20 m: one missed plus one false, total 20.
    t=3: a confirmed track at the truth, plus a tentative one far away
         (ignored): total 0.
    t=4: a false track alone (no truth): false sqrt(200).
    """
    o = (0.0, 0.0, 50.0)
    run = Run(
        truth=[Truth(float(t), "UAV-A", o) for t in range(4)],
        tracks=[
            Track(0.0, 1, (3.0, 4.0, 170.0)),
            Track(0.0, 2, (500.0, 0.0, 50.0)),
            Track(2.0, 1, (12.0, 16.0, 50.0)),
            Track(3.0, 1, (0.0, 0.0, 50.0)),
            Track(3.0, 9, (300.0, 0.0, 50.0), status="tentative"),
            Track(4.0, 3, (10.0, 10.0, 50.0)),
        ],
    )
    s200 = math.sqrt(200.0)
    per_frame = [  # total, loc, missed, false
        (15.0, 5.0, 0.0, s200),
        (s200, 0.0, s200, 0.0),
        (20.0, 0.0, s200, s200),
        (0.0, 0.0, 0.0, 0.0),
        (s200, 0.0, 0.0, s200),
    ]
    hand = dict(
        zip(
            ["mean_m", "localisation_m", "missed_m", "false_m"],
            (sum(col) / len(per_frame) for col in zip(*per_frame)),
        )
    )
    hand["false_tracks_per_frame"] = 3 / 5
    hand["missed_targets_per_frame"] = 2 / 5
    ref = stonesoup_gospa(run)
    for key, want in hand.items():
        assert math.isclose(ref[key], want, abs_tol=1e-12), f"Stone Soup {key}: {ref[key]} vs hand {want}"
    ours = score(run)
    assert ours["counts"]["frames"] == 5
    assert ours["counts"]["tentative_ignored"] == 1
    assert_gospa_matches(ours, hand, tol=1e-12)
    # Mean of roots: the mean components do not recombine into the mean total.
    recombined = math.sqrt(sum(ours["gospa"][k] ** 2 for k in ("localisation_m", "missed_m", "false_m")))
    assert recombined != pytest.approx(ours["gospa"]["mean_m"], abs=1e-3)
