"""The isac-uav chain (5G uplink-SRS ISAC: channel -> PHY -> tracker ->
scoring) as a Python library, running the same Rust engine as the `isac`
binary.

    import isac
    s = isac.Scenario.load("paper-3uav").set("tracker.preset", "paper")
    run = isac.run(s, seed=1)
    run.summary["coverage"], run.tracks.head()

Tables (`run.truth`, `run.detections`, `run.tracks`, `run.metrics_per_cpi`)
are pandas DataFrames when pandas is importable, else numpy structured
arrays. Stages one at a time: `Channel(s).cpi(k)` (the 8-port frame as
complex64), `Phy(s).process(frame)` (the detection report),
`Tracker(s).step(report)` (track records). `isac.stonesoup` adapts reports
to Stone Soup and its tracks back to `isac.score`.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import weakref
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

import numpy as np

from . import _isac, _tables
from ._isac import ScenarioError

__all__ = [
    "Scenario", "ScenarioError", "Run", "Channel", "Phy", "Tracker", "RdMap",
    "scenarios", "run", "open_run", "score", "campaign",
]


def scenarios() -> dict[str, str]:
    """The embedded scenarios, name -> description (as `isac scenarios` lists them)."""
    return dict(_isac.scenarios())


class Scenario:
    """A validated scenario and its `--set` overrides."""

    def __init__(self, native: "_isac.Scenario"):
        self._native = native

    @classmethod
    def load(cls, arg: Union[str, os.PathLike]) -> "Scenario":
        """An embedded scenario by name (`"paper-3uav"`) or a TOML file by path."""
        return cls(_isac.Scenario.load(os.fspath(arg)))

    @classmethod
    def from_toml(cls, text: str, name: str = "inline") -> "Scenario":
        """A scenario from TOML text; `name` is the name a run records."""
        return cls(_isac.Scenario.from_toml(text, name))

    def set(self, key: str, value: Any) -> "Scenario":
        """Apply `key = value` as `isac run --set key=value` does; raises
        `ScenarioError` (its `field` naming the field) as `--set` refuses.
        Returns the scenario itself, so calls chain."""
        self._native = self._native.with_set(key, value)
        return self

    def copy(self) -> "Scenario":
        """An independent copy (later `set`s do not touch this one)."""
        return Scenario(self._native)

    name = property(lambda self: self._native.name, doc="Its name (the file stem).")
    text = property(lambda self: self._native.text, doc="The TOML text, before overrides.")
    overrides = property(lambda self: list(self._native.overrides),
                         doc="The `--set` overrides as `key=value` texts, in order.")
    origin = property(lambda self: self._native.origin, doc="Where it was read from.")
    cpi_count = property(lambda self: self._native.cpi_count, doc="CPIs of a run.")

    def cpi_time_s(self, cpi: int) -> float:
        """Sensor time of CPI `cpi` (its report's and tracks' `t`), s."""
        return self._native.cpi_time_s(cpi)

    @property
    def tracker(self) -> dict:
        """The tracker's settings in force (preset and overrides applied)."""
        return json.loads(self._native.tracker_json())

    def __repr__(self) -> str:
        return repr(self._native)


def _scenario(s: Union[Scenario, str, os.PathLike]) -> Scenario:
    return s if isinstance(s, Scenario) else Scenario.load(s)


class RdMap:
    """One CPI's range-Doppler power map (dB), downsampled as the PHY displays it.

    `power_db[i, j]` is Doppler row i (range rate `range_rate_mps[i]`) and
    range column j (excess range `excess_range_m[j]`, cell starts);
    `detections` is an (n, 3) array of (excess range m, range rate m/s, S/N dB).
    """

    def __init__(self, m: dict):
        self.cpi: int = m["cpi"]
        rows, cols = m["rows"], m["cols"]
        self.power_db = np.asarray(m["power_db"], dtype=np.float32).reshape(rows, cols)
        self.excess_range_m = m["excess_range_m0"] + m["excess_range_step_m"] * np.arange(cols)
        self.range_rate_mps = m["range_rate_mps0"] + m["range_rate_step_mps"] * np.arange(rows)
        self.detections = np.asarray(m["detections"], dtype=float).reshape(-1, 3)

    def __repr__(self) -> str:
        return f"RdMap(cpi={self.cpi}, shape={self.power_db.shape})"


class Run:
    """A run directory, read through isac-record's reader."""

    def __init__(self, path: Union[str, os.PathLike], scenario: Optional[Scenario] = None,
                 seed: Optional[int] = None):
        self.path = Path(path)
        raw = _isac.read_run(os.fspath(self.path))
        self.summary: dict = json.loads(raw["summary"])
        #: The detection reports as dicts (the lines of detections.jsonl).
        self.reports: list[dict] = json.loads(raw["detections"])
        #: The track records as dicts (the lines of tracks.jsonl).
        self.track_records: list[dict] = json.loads(raw["tracks"])
        self._truth = json.loads(raw["truth"])
        self.truth = _tables.truth_table(self._truth)
        self.detections = _tables.detection_table(self.reports)
        self.tracks = _tables.track_table(self.track_records)
        self.metrics_per_cpi = (_tables.csv_table(json.loads(raw["metrics_per_cpi"]))
                                if "metrics_per_cpi" in raw else None)
        self.scenario = scenario
        self.seed = seed

    def rd_map(self, cpi: int) -> RdMap:
        """The range-Doppler map of CPI `cpi` (recomputed exactly: neither
        channel nor PHY keeps state between CPIs)."""
        if self.scenario is None or self.seed is None:
            raise ValueError("rd_map: this run was opened without its scenario and seed")
        return RdMap(json.loads(_isac.rd_map(self.scenario._native, self.seed, cpi)))

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"


def run(scenario: Union[Scenario, str, os.PathLike], seed: int = 1,
        out: Union[str, os.PathLike, None] = None, force: bool = False) -> Run:
    """Run the whole chain in process, as `isac run SCENARIO --seed SEED --c2
    none` (the GIL is released while it runs). `out` is the run directory;
    by default a temporary one, removed when the returned `Run` is collected."""
    s = _scenario(scenario)
    tmp = None
    if out is None:
        tmp = Path(tempfile.mkdtemp(prefix="isac-run-"))
        out = tmp / "run"
    path = _isac.run(s._native, int(seed), os.fspath(out), force)
    r = Run(path, s, int(seed))
    if tmp is not None:
        weakref.finalize(r, shutil.rmtree, tmp, True)
    return r


def open_run(path: Union[str, os.PathLike], scenario=None, seed: Optional[int] = None) -> Run:
    """Read an existing run directory (`scenario` and `seed` enable `rd_map`)."""
    return Run(path, None if scenario is None else _scenario(scenario), seed)


class Frame(np.ndarray):
    """A CPI's channel estimates: complex64 `(occasions, ports, tones)`, with
    the CPI index `cpi` and its first occasion's sensor time `t0_s`."""

    def __array_finalize__(self, obj):
        self.cpi = getattr(obj, "cpi", None)
        self.t0_s = getattr(obj, "t0_s", None)


class Channel:
    """The scenario's channel emulator (every random stream seeded by `seed`)."""

    def __init__(self, scenario: Union[Scenario, str], seed: int = 1):
        self.scenario = _scenario(scenario)
        self._native = _isac.Channel(self.scenario._native, int(seed))

    def cpi(self, k: int) -> Frame:
        """CPI `k`'s frame: complex64 `(occasions, ports, tones)`."""
        data, occ, ports, tones, t0 = self._native.cpi(int(k))
        f = np.frombuffer(data, dtype="<c8").reshape(occ, ports, tones).copy().view(Frame)
        f.cpi, f.t0_s = int(k), t0
        return f


class Phy:
    """The scenario's PHY sensing stage (a frame in, a detection report out)."""

    def __init__(self, scenario: Union[Scenario, str]):
        self.scenario = _scenario(scenario)
        self._native = _isac.Phy(self.scenario._native)
        self._last: Optional[str] = None

    @property
    def shape(self) -> tuple[int, int, int]:
        """The frame shape it takes: (occasions, ports, tones)."""
        return self._native.shape

    def process(self, frame: np.ndarray, cpi: Optional[int] = None,
                t0_s: Optional[float] = None) -> dict:
        """Detect one CPI: `frame` complex `(occasions, ports, tones)` (a
        `Channel.cpi` frame carries its `cpi` and `t0_s`; any other array
        needs `cpi`). Returns the report (a line of detections.jsonl) as a dict."""
        cpi = getattr(frame, "cpi", None) if cpi is None else cpi
        if cpi is None:
            raise ValueError("process: give `cpi` for a frame that does not carry one")
        arr = np.asarray(frame)
        if arr.shape != tuple(self.shape):
            raise ValueError(f"frame: shape {arr.shape}, the PHY takes {tuple(self.shape)}")
        if t0_s is None:
            t0_s = getattr(frame, "t0_s", None)
        if t0_s is None:
            t0_s = self.scenario.cpi_time_s(int(cpi))
        data = np.ascontiguousarray(arr, dtype="<c8").tobytes()
        self._last = self._native.process(data, int(cpi), float(t0_s),
                                          self.scenario.cpi_time_s(int(cpi)))
        return json.loads(self._last)

    def rd_map(self) -> RdMap:
        """The range-Doppler map of the last frame processed."""
        if self._last is None:
            raise ValueError("rd_map: no frame processed yet")
        return RdMap(json.loads(self._native.rd_map(self._last)))


class Tracker:
    """The multi-target tracker: a scenario's settings (preset and
    overrides applied), or a settings dict (isac-tracker's `TrackerConfig`)."""

    def __init__(self, config: Union[Scenario, Mapping, str]):
        if isinstance(config, Mapping):
            cfg = json.dumps(dict(config))
        else:
            cfg = _scenario(config)._native.tracker_json()
        self._native = _isac.Tracker(cfg)

    def step(self, report: dict) -> list[dict]:
        """Track one report (dict, as `Phy.process` returns); the CPI's
        published track records (dicts, the lines of tracks.jsonl)."""
        return json.loads(self._native.step(json.dumps(report)))

    @property
    def stats(self) -> dict:
        """Counters so far (births, confirmations, deletions, ...)."""
        return json.loads(self._native.stats_json())


def score(scenario: Union[Scenario, str], truth, tracks, detections=None) -> dict:
    """Score tracks against truth as `isac score` does, with the scenario's
    settings; the summary (summary.json's schema) as a dict.

    `truth`: a truth table (`Run.truth`) or truth samples; `tracks`: a track
    table or track records (dicts as in tracks.jsonl); `detections`: the
    reports (dicts) for the detection metrics. Every record must lie on the
    scenario's CPI grid (the error names the first that does not)."""
    s = _scenario(scenario)
    t = json.dumps(_tables.truth_records(truth))
    recs = _tables.track_records(tracks)
    for i, r in enumerate(recs):
        if not np.isfinite(r["last_snr_db"]):
            raise ValueError(f"tracks[{i}] (t {r['t']} s, id {r['id']}): last_snr_db "
                             f"{r['last_snr_db']} is not a finite number")
    k = json.dumps(recs)
    d = None if detections is None else json.dumps(list(detections))
    return json.loads(_isac.score(s._native, t, k, d))


def _vs_texts(vs: Union[Mapping[str, Any], Iterable[str], None]) -> list[str]:
    if vs is None:
        return []
    if isinstance(vs, Mapping):
        def text(v):
            return ("true" if v else "false") if isinstance(v, bool) else str(v)
        return [f"{k}={text(v)}" for k, v in vs.items()]
    return list(vs)


def campaign(scenario: Union[Scenario, str], seeds: Union[int, Iterable[int]] = 10,
             vs: Union[Mapping[str, Any], Iterable[str], None] = None,
             out: Union[str, os.PathLike, None] = None, jobs: Optional[int] = None):
    """A paired campaign, as `isac campaign SCENARIO --seeds N --vs K=V`:
    arm A the scenario, arm B with `vs` applied. `seeds` a count or a
    contiguous range. Returns the paired table, one row per metric (arm
    means, B - A, its confidence interval and p-value); the campaign's
    directory and raw summary are its `attrs` (DataFrame) or a second value
    (without pandas: `(table, info)`)."""
    s = _scenario(scenario)
    if isinstance(seeds, int):
        start, n = 1, seeds
    else:
        seq = [int(x) for x in seeds]
        if not seq or seq != list(range(seq[0], seq[0] + len(seq))):
            raise ValueError(f"seeds: a campaign runs a contiguous range, got {seq}")
        start, n = seq[0], len(seq)
    tmp = None
    if out is None:
        tmp = Path(tempfile.mkdtemp(prefix="isac-campaign-"))
        out = tmp / "campaign"
    try:
        path, summary_json = _isac.campaign(s._native, n, start, _vs_texts(vs),
                                            os.fspath(out), jobs)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    summary = json.loads(summary_json)
    rows = []
    comparison = summary.get("comparison") or {}
    for name, a in summary["metrics"].items():
        row = {"metric": name, "a_mean": a["mean"], "a_sd": a.get("sd"), "n_a": a["n"]}
        c = comparison.get(name)
        b = (summary.get("metrics_b") or {}).get(name)
        row.update({
            "b_mean": None if b is None else b["mean"],
            "b_sd": None if b is None else b.get("sd"),
            "n_b": None if b is None else b["n"],
            "diff_mean": None if c is None else c["diff_mean"],
            "ci_low": None if c is None else c.get("ci_low"),
            "ci_high": None if c is None else c.get("ci_high"),
            "p_value": None if c is None else c.get("p_value"),
            "test": None if c is None else c.get("test"),
        })
        rows.append(row)
    cols = ["metric", "a_mean", "a_sd", "n_a", "b_mean", "b_sd", "n_b", "diff_mean",
            "ci_low", "ci_high", "p_value", "test"]
    tab = _tables.table(rows, cols)
    info = {"dir": None if tmp is not None else path, "summary": summary}
    if _tables.have_pandas():
        tab.attrs.update(info)
        return tab
    return tab, info
