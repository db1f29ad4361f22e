"""Shared helpers of the Python cross-checks.

The checks feed the same truth / track files to our scorer (`isac score`, the
release binary) and to public implementations (Stone Soup, motmetrics), then
compare the numbers. This file holds the data model, the file writers, the
binary hook and the deterministic random scene generators (numpy seeds).

Scoring defaults under test (docs/metrics.md): horizontal (x, y) distance,
scoring gate 20 m (inclusive), GOSPA c = 20 m, p = 2, alpha = 2, confirmed
tracks only.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "paper-3uav-ideal.toml"

#: CPI grid of SCENARIO: CPI k's reference time is CPI_T0_S + k CPI_S.
CPI_T0_S = 0.315
CPI_S = 0.64

#: Scoring gate, metres (docs/metrics.md, `scoring_gate_m`).
GATE_M = 20.0
#: GOSPA cut-off and order (docs/metrics.md, `gospa.c_m`, `gospa.p`).
GOSPA_C_M = 20.0
GOSPA_P = 2.0
#: Attribution radius of our per-CPI identity assignment, metres.
ASSIGNMENT_RADIUS_M = 100.0
#: Random data keep every truth-track distance at least this far from the
#: gate / cut-off, so float rounding (hypot vs. a squared sum) cannot flip a
#: pair across the boundary. Boundary cases are hand-built instead.
BOUNDARY_MARGIN_M = 1e-6


@dataclass(frozen=True)
class Truth:
    """One truth sample (a row of truth.csv)."""

    t: float
    target: str
    pos: tuple[float, float, float]
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Track:
    """One published track record (a line of tracks.jsonl)."""

    t: float
    id: int
    pos: tuple[float, float, float]
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)
    status: str = "confirmed"


@dataclass
class Run:
    """Truth and tracks of one scored run."""

    truth: list[Truth]
    tracks: list[Track]

    def scored_tracks(self) -> list[Track]:
        """The records our scorer scores by default: confirmed only."""
        return [r for r in self.tracks if r.status == "confirmed"]

    def frames(self) -> list[tuple[float, list[Truth], list[Track]]]:
        """Frames as our scorer forms them: the union of truth and scored-track
        times, in time order (times here are exact, so equality is the key)."""
        tracks = self.scored_tracks()
        times = sorted({s.t for s in self.truth} | {r.t for r in tracks})
        by_t_truth: dict[float, list[Truth]] = {t: [] for t in times}
        by_t_track: dict[float, list[Track]] = {t: [] for t in times}
        for s in self.truth:
            by_t_truth[s.t].append(s)
        for r in tracks:
            by_t_track[r.t].append(r)
        return [(t, by_t_truth[t], by_t_track[t]) for t in times]


def horizontal_m(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    """Horizontal (x, y) distance, metres."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


def on_cpi_grid(run: Run) -> Run:
    """The run with its i-th distinct time moved to CPI i of SCENARIO and its
    records in time order, as a run writes them (`isac score` refuses records
    off the scenario's CPI grid or going backwards). Frames keep their
    contents and their order, so no metric checked here changes."""
    times = sorted({s.t for s in run.truth} | {r.t for r in run.tracks})
    at = {t: CPI_T0_S + CPI_S * i for i, t in enumerate(times)}
    truth = sorted((replace(s, t=at[s.t]) for s in run.truth), key=lambda s: s.t)
    tracks = sorted((replace(r, t=at[r.t]) for r in run.tracks), key=lambda r: r.t)
    return Run(truth, tracks)


def write_truth_csv(path: Path, truth: list[Truth]) -> None:
    """truth.csv with the header `t,target,x,y,z,vx,vy,vz` (repr floats round-trip)."""
    lines = ["t,target,x,y,z,vx,vy,vz"]
    for s in truth:
        vals = [s.t, *s.pos, *s.vel]
        lines.append(",".join([repr(float(vals[0])), s.target] + [repr(float(v)) for v in vals[1:]]))
    path.write_text("\n".join(lines) + "\n")


def write_tracks_jsonl(path: Path, tracks: list[Track]) -> None:
    """tracks.jsonl: one isac_types::TrackRecord per line."""
    cov = np.diag([25.0, 25.0, 100.0, 1.0, 1.0, 1.0]).tolist()
    with path.open("w") as f:
        for r in tracks:
            rec = {
                "t": float(r.t),
                "id": int(r.id),
                "state": [float(v) for v in (*r.pos, *r.vel)],
                "covariance": cov,
                "status": r.status,
                "coasted": False,
                "altitude_source": "measured",
                "last_snr_db": 15.0,
            }
            f.write(json.dumps(rec) + "\n")


def isac_binary() -> Path:
    """The `isac` release binary: $ISAC_BIN, else <repo>/target/release/isac."""
    env = os.environ.get("ISAC_BIN")
    return Path(env) if env else REPO / "target" / "release" / "isac"


@pytest.fixture(scope="session")
def isac_bin() -> Path:
    """Path of the scorer binary; fails (does not skip) when it is missing."""
    path = isac_binary()
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(
            f"isac binary not found at {path}: build it with "
            "`cargo build --release -p isac-cli` or point ISAC_BIN at it",
            pytrace=False,
        )
    return path


@pytest.fixture
def score(isac_bin: Path, tmp_path: Path):
    """Callable `score(run) -> summary dict`: writes the run's files and runs
    `isac score scenarios/paper-3uav-ideal.toml --truth .. --tracks ..`."""
    counter = iter(range(1_000_000))

    def _score(run: Run) -> dict:
        k = next(counter)
        truth_path = tmp_path / f"truth{k}.csv"
        tracks_path = tmp_path / f"tracks{k}.jsonl"
        gridded = on_cpi_grid(run)
        write_truth_csv(truth_path, gridded.truth)
        write_tracks_jsonl(tracks_path, gridded.tracks)
        cmd = [
            str(isac_bin),
            "score",
            str(SCENARIO),
            "--truth",
            str(truth_path),
            "--tracks",
            str(tracks_path),
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO)
        assert proc.returncode == 0, f"`{' '.join(cmd)}` failed:\n{proc.stderr}"
        return json.loads(proc.stdout)

    return _score


def _clear_of_boundaries(truths: list[Truth], pos: tuple[float, float, float]) -> bool:
    """No truth sits within BOUNDARY_MARGIN_M of the gate / cut-off from `pos`."""
    edges = {GATE_M, GOSPA_C_M, ASSIGNMENT_RADIUS_M}
    return all(
        abs(horizontal_m(s.pos, pos) - e) > BOUNDARY_MARGIN_M for s in truths for e in edges
    )


def crowded_run(seed: int, n_frames: int = 60, n_targets: int = 4) -> Run:
    """A crowded random scene for set-level metrics (GOSPA, IDF1).

    Targets share a 120 m x 120 m patch, appear and leave at random times and
    drop out now and then. Each present target gets a track with probability
    0.8 whose horizontal error is N(0, 9 m) per axis (so some fall outside the
    gate and the cut-off); its id is re-minted with probability 0.06 and two
    targets swap ids with probability 0.04 per frame. False tracks arrive as
    Poisson(0.8) per frame, some of them persist a few frames. About 8 % of
    all records are tentative (our scorer must ignore them). Altitudes of truth
    and tracks differ by tens of metres, so a 3-D distance would disagree.
    """
    rng = np.random.default_rng(seed)
    names = [f"UAV-{chr(ord('A') + k)}" for k in range(n_targets)]
    start = rng.uniform(-60.0, 60.0, size=(n_targets, 2))
    vel = rng.uniform(-4.0, 4.0, size=(n_targets, 2))
    alt = rng.uniform(20.0, 120.0, size=n_targets)
    birth = rng.integers(0, n_frames // 3, size=n_targets)
    death = rng.integers(2 * n_frames // 3, n_frames + 1, size=n_targets)
    next_id = 1
    cur_id: list[int] = []
    for _ in range(n_targets):
        cur_id.append(next_id)
        next_id += 1
    truth: list[Truth] = []
    tracks: list[Track] = []
    persistent_false: list[tuple[int, np.ndarray, int]] = []  # (id, xy, frames left)
    for k in range(n_frames):
        t = round(0.25 * k, 6)
        present = [i for i in range(n_targets) if birth[i] <= k < death[i] and rng.random() > 0.07]
        frame_truth = []
        for i in present:
            xy = start[i] + vel[i] * t
            pos = (float(xy[0]), float(xy[1]), float(alt[i]))
            frame_truth.append(Truth(t, names[i], pos, (float(vel[i][0]), float(vel[i][1]), 0.0)))
        truth.extend(frame_truth)
        if len(present) >= 2 and rng.random() < 0.04:
            a, b = rng.choice(present, size=2, replace=False)
            cur_id[a], cur_id[b] = cur_id[b], cur_id[a]
        frame_tracks: list[Track] = []

        def place(center: np.ndarray, sigma: float) -> tuple[float, float, float]:
            while True:
                xy = center + rng.normal(0.0, sigma, size=2)
                pos = (float(xy[0]), float(xy[1]), float(rng.uniform(0.0, 150.0)))
                if _clear_of_boundaries(frame_truth, pos):
                    return pos

        for i in present:
            if rng.random() < 0.06:
                cur_id[i] = next_id
                next_id += 1
            if rng.random() < 0.8:
                xy = start[i] + vel[i] * t
                status = "tentative" if rng.random() < 0.08 else "confirmed"
                frame_tracks.append(Track(t, cur_id[i], place(xy, 9.0), status=status))
        for _ in range(rng.poisson(0.8)):
            life = int(rng.integers(1, 6))
            persistent_false.append((next_id, rng.uniform(-80.0, 80.0, size=2), life))
            next_id += 1
        still = []
        for fid, xy, life in persistent_false:
            status = "tentative" if rng.random() < 0.08 else "confirmed"
            frame_tracks.append(Track(t, fid, place(xy, 2.0), status=status))
            if life > 1:
                still.append((fid, xy, life - 1))
        persistent_false = still
        tracks.extend(frame_tracks)
    return Run(truth, tracks)


def separated_run(seed: int, n_frames: int = 50, n_targets: int = 3) -> Run:
    """A random scene in which every matching rule gives the same answer.

    Targets sit 1 km apart. In each frame a present target has at most one
    track near it, and that track is either well inside the gate (error
    < 19 m) or far outside the attribution radius (> 150 m from every
    target), so the per-CPI optimal assignment, CLEAR-MOT's sticky matching
    and the gate agree on every pair. Identities still change: re-minted ids,
    and ids that migrate from one target to another.
    """
    rng = np.random.default_rng(seed)
    names = [f"T{k}" for k in range(n_targets)]
    centre = np.array([[1000.0 * k, 0.0] for k in range(n_targets)])
    cur_id = list(range(1, n_targets + 1))
    next_id = n_targets + 1
    birth = rng.integers(0, 10, size=n_targets)
    truth: list[Truth] = []
    tracks: list[Track] = []
    for k in range(n_frames):
        t = round(0.5 + 0.125 * k, 6)
        present = [i for i in range(n_targets) if k >= birth[i] and rng.random() > 0.05]
        for i in present:
            xy = centre[i] + np.array([3.0 * math.sin(0.1 * k + i), 2.0 * k / n_frames])
            truth.append(Truth(t, names[i], (float(xy[0]), float(xy[1]), 50.0)))
        if len(present) >= 2 and rng.random() < 0.05:
            a, b = rng.choice(present, size=2, replace=False)
            cur_id[b] = cur_id[a]  # id migrates from a to b ...
            cur_id[a] = next_id  # ... and a gets a fresh one
            next_id += 1
        used: set[int] = set()
        for i in present:
            if rng.random() < 0.05:
                cur_id[i] = next_id
                next_id += 1
            u = rng.random()
            xy = centre[i] + np.array([3.0 * math.sin(0.1 * k + i), 2.0 * k / n_frames])
            if u < 0.75:  # inside the gate
                r = rng.uniform(0.0, 19.0)
            elif u < 0.85:  # a displaced record of this track: far off
                r = rng.uniform(150.0, 300.0)
            else:  # no record this frame
                continue
            ang = rng.uniform(0.0, 2.0 * math.pi)
            pos = (float(xy[0] + r * math.cos(ang)), float(xy[1] + r * math.sin(ang)), 60.0)
            assert cur_id[i] not in used
            used.add(cur_id[i])
            tracks.append(Track(t, cur_id[i], pos))
    return Run(truth, tracks)
