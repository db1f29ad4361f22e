"""Records (the run directory's JSON schemas) as tables: pandas DataFrames
when pandas is importable, else numpy structured arrays."""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import numpy as np

try:  # pandas is optional: numpy structured arrays without it
    import pandas as _pd
except ImportError:  # pragma: no cover - exercised only without pandas
    _pd = None

STATE = ("x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps")


def have_pandas() -> bool:
    """Whether tables are DataFrames (True) or numpy structured arrays."""
    return _pd is not None


def _dtype(values: Sequence[Any]):
    if all(isinstance(v, bool) for v in values):
        return np.bool_
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.int64
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) or v is None for v in values):
        return np.float64
    if all(isinstance(v, str) for v in values):
        return f"U{max((len(v) for v in values), default=1) or 1}"
    return object


def table(rows: list[dict], columns: Iterable[str]):
    """`rows` (dicts holding every name of `columns`) as a table with those columns."""
    columns = list(columns)
    if _pd is not None:
        return _pd.DataFrame.from_records(rows, columns=columns)
    cols = {c: [r.get(c) for r in rows] for c in columns}
    dtype = [(c, _dtype(v)) for c, v in cols.items()]
    out = np.empty(len(rows), dtype=dtype)
    for c, (_, dt) in zip(columns, dtype):
        vals = cols[c]
        if dt is np.float64:
            vals = [np.nan if v is None else v for v in vals]
        out[c] = vals
    return out


def records(tab) -> list[dict]:
    """A table (DataFrame, structured array or list of dicts) as a list of dicts."""
    if isinstance(tab, list):
        return tab
    if hasattr(tab, "to_dict") and hasattr(tab, "columns"):  # a DataFrame
        return tab.to_dict(orient="records")
    if isinstance(tab, np.ndarray) and tab.dtype.names:
        def plain(v):
            return v.item() if isinstance(v, np.generic) else v
        return [{n: plain(row[n]) for n in tab.dtype.names} for row in tab]
    raise TypeError(f"expected a DataFrame, a structured array or a list of dicts, "
                    f"got {type(tab).__name__}")


def truth_table(samples: list[dict]):
    """truth.csv: one row per target and CPI."""
    rows = [{"t": s["t"], "target": s["target"],
             "x_m": s["position_m"]["x"], "y_m": s["position_m"]["y"],
             "z_m": s["position_m"]["z"], "vx_mps": s["velocity_mps"]["x"],
             "vy_mps": s["velocity_mps"]["y"], "vz_mps": s["velocity_mps"]["z"]}
            for s in samples]
    return table(rows, ["t", "target", *STATE])


def truth_records(tab) -> list[dict]:
    """A truth table back into isac's truth samples."""
    out = []
    for r in records(tab):
        if "position_m" in r:
            out.append(r)
            continue
        out.append({"t": float(r["t"]), "target": str(r["target"]),
                    "position_m": {"x": float(r["x_m"]), "y": float(r["y_m"]),
                                   "z": float(r["z_m"])},
                    "velocity_mps": {"x": float(r.get("vx_mps", 0.0)),
                                     "y": float(r.get("vy_mps", 0.0)),
                                     "z": float(r.get("vz_mps", 0.0))}})
    return out


TRACK_COLUMNS = ["t", "id", *STATE, "status", "coasted", "altitude_source",
                 "last_snr_db", "covariance"]


def track_table(recs: list[dict]):
    """tracks.jsonl: one row per published track record; `covariance` the
    6 x 6 matrix over (x, y, z, vx, vy, vz) as an array."""
    rows = []
    for r in recs:
        row = {k: r[k] for k in ("t", "id", "status", "coasted", "altitude_source",
                                 "last_snr_db")}
        row.update(zip(STATE, r["state"]))
        row["covariance"] = np.asarray(r["covariance"], dtype=float)
        rows.append(row)
    return table(rows, TRACK_COLUMNS)


def track_records(tab) -> list[dict]:
    """A track table (or list of isac track records) back into isac's track records."""
    out = []
    for r in records(tab):
        if "state" in r:
            out.append(r)
            continue
        cov = r.get("covariance")
        cov = np.eye(6) if cov is None else np.asarray(cov, dtype=float)
        out.append({"t": float(r["t"]), "id": int(r["id"]),
                    "state": [float(r[c]) for c in STATE],
                    "covariance": cov.tolist(),
                    "status": str(r.get("status", "confirmed")),
                    "coasted": bool(r.get("coasted", False)),
                    "altitude_source": str(r.get("altitude_source", "measured")),
                    "last_snr_db": float(r.get("last_snr_db", float("nan")))})
    return out


DETECTION_FIELDS = ["excess_range_m", "range_rate_mps", "azimuth_deg", "elevation_deg",
                    "snr_db", "power_db", "range_bin", "doppler_bin", "sources",
                    "residual_db"]


def detection_table(reports: list[dict]):
    """detections.jsonl: one row per detection, with its report's `cpi` and `t`."""
    rows = []
    for rep in reports:
        for d in rep["detections"]:
            row = {"cpi": rep["cpi"], "t": rep["t"]}
            row.update({k: d.get(k) for k in DETECTION_FIELDS})
            rows.append(row)
    return table(rows, ["cpi", "t", *DETECTION_FIELDS])


def csv_table(block: dict):
    """A CSV file read by isac-record (`{"columns": [...], "rows": [[text, ...]]}`),
    numbers as numbers."""
    def num(v: str):
        try:
            f = float(v)
        except ValueError:
            return v
        return int(v) if v.lstrip("-").isdigit() else f

    cols = block["columns"]
    rows = [dict(zip(cols, (num(v) for v in row))) for row in block["rows"]]
    return table(rows, cols)
