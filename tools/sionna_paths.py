#!/usr/bin/env python3
"""Write an isac-uav path file (docs/channel.md, "Path files") from a Sionna RT scene.

TARGETS: Sionna RT as shipped with Sionna 1.x / 2.x (the Mitsuba-3 / Dr.Jit based
`sionna-rt` package, >= 1.0: `sionna.rt.PathSolver`, `Paths.a` as a (real, imag)
tuple of tensors, `Paths.tau/theta_r/phi_r/doppler/interactions/valid`).
It does NOT work with the TensorFlow-based Sionna 0.x RT (`scene.compute_paths`).
Runs on CPU with Dr.Jit's LLVM backend (`mi.set_variant("llvm_ad_mono_polarized")`
is chosen by sionna.rt automatically when no GPU is present). Optional for users,
not part of CI; untested here (no Sionna in the build environment).

What it computes, per time step t (default every 0.1 s over the scenario):

* static paths UE -> gNB with max_depth 1 on a flat ground plane (a two-triangle
  PLY at z = 0 covering the scene boundary, ITU "very dry ground" by default):
  kind `los` (no interaction) and `ground` (one specular reflection);
* per target, the bistatic echo as two ray-traced legs, UE -> target and
  target -> gNB, each with its LOS and ground-bounce paths, combined with the
  declared RCS sigma by the bistatic radar equation:
      a = a_1 * a_2 * sqrt(4 pi sigma) / lambda,  tau = tau_1 + tau_2,
      f_D = f_D1 + f_D2,  arrival direction = leg 2's arrival at the gNB.
  LOS/LOS is `target`, reflected/LOS is `ground-target`, LOS/reflected is
  `target-ground`; the double bounce (reflected/reflected) has no kind and is
  dropped (its count is printed). The UAV itself is not meshed: as the paper
  notes, absolute RCS must be imposed anyway, so the declared `rcs_dbsm` is used.

Antennas are single isotropic V-polarized elements at the UE and at the gNB
phase centre; the emulator applies the 2x4 UPA phases from the arrival angles,
so `synthetic_array` is irrelevant here.

Usage:
    python tools/sionna_paths.py scenarios/paper-3uav.toml -o paths.json [--dt 0.1]
then run with `--set channel.path_file=paths.json`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore

C = 299_792_458.0

WAVEFORM_DEFAULTS = {
    "carrier_hz": 3319.68e6,
    "srs_period_s": 0.01,
    "occasions_per_cpi": 64,
}


# ---------------------------------------------------------------- scenario ---

class Trajectory:
    """Straight segments between waypoints at constant speed (as isac-scenario)."""

    def __init__(self, waypoints, speed_mps, start_time_s):
        self.w = [tuple(map(float, p)) for p in waypoints]
        self.v = float(speed_mps)
        self.t0 = float(start_time_s)
        self.cum = [0.0]
        for a, b in zip(self.w, self.w[1:]):
            self.cum.append(self.cum[-1] + math.dist(a, b))

    def end_time_s(self):
        return self.t0 + self.cum[-1] / self.v

    def state_at(self, t):
        if t < self.t0 or t > self.end_time_s():
            return None
        s = min((t - self.t0) * self.v, self.cum[-1])
        i = max(0, min(len(self.w) - 2, next((k for k in range(1, len(self.cum)) if self.cum[k] >= s), 1) - 1))
        a, b = self.w[i], self.w[i + 1]
        seg = self.cum[i + 1] - self.cum[i]
        d = [(bb - aa) / seg for aa, bb in zip(a, b)]
        p = [aa + dd * (s - self.cum[i]) for aa, dd in zip(a, d)]
        return p, [dd * self.v for dd in d]


def load_scenario(path):
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    wf = dict(WAVEFORM_DEFAULTS)
    wf.update(raw.get("waveform", {}))
    targets = []
    for t in raw.get("targets", []):
        if "waypoints_m" not in t:
            sys.exit(
                f"{path}: target {t.get('name', '?')!r} uses the segment form (turns, holds, "
                "speed profile), which this tool does not evaluate; give it waypoints_m "
                "and speed_mps, or write the path file from isac's own channel"
            )
        targets.append({
            "name": t["name"],
            "rcs_m2": 10 ** (float(t["rcs_dbsm"]) / 10),
            "traj": Trajectory(t["waypoints_m"], t["speed_mps"], t.get("start_time_s", 0.0)),
        })
    scene = raw["scene"]
    duration = scene.get("duration_s")
    if duration is None:
        duration = max((t["traj"].end_time_s() for t in targets), default=0.0)
    cpi_s = wf["occasions_per_cpi"] * wf["srs_period_s"]
    cpis = int(math.floor(duration / cpi_s + 1e-9))
    if cpis < 1:
        sys.exit(f"{path}: scene shorter than one CPI")
    last_occasion = (cpis * wf["occasions_per_cpi"] - 1) * wf["srs_period_s"]
    return {
        "raw": raw,
        "carrier_hz": float(wf["carrier_hz"]),
        "gnb": [float(x) for x in raw["gnb"]["position_m"]],
        "boresight_deg": float(raw["gnb"].get("boresight_deg", 0.0)),
        "ue": [float(x) for x in raw["ue"]["position_m"]],
        "targets": targets,
        "duration_s": float(duration),
        "last_occasion_s": last_occasion,
        "bounds": (scene["x_min_m"], scene["x_max_m"], scene["y_min_m"], scene["y_max_m"]),
    }


# ------------------------------------------------------------------- scene ---

def write_ground_scene(directory: Path, bounds, material: str, margin_m: float) -> Path:
    x0, x1, y0, y1 = bounds
    x0, x1, y0, y1 = x0 - margin_m, x1 + margin_m, y0 - margin_m, y1 + margin_m
    ply = directory / "ground.ply"
    ply.write_text(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        f"{x0} {y0} 0\n{x1} {y0} 0\n{x1} {y1} 0\n{x0} {y1} 0\n3 0 1 2\n3 0 2 3\n"
    )
    xml = directory / "scene.xml"
    xml.write_text(
        '<scene version="2.1.0">\n'
        f'  <bsdf type="itu-radio-material" id="mat-ground">\n'
        f'    <string name="type" value="{material}"/>\n'
        '    <float name="thickness" value="1.0"/>\n'
        '  </bsdf>\n'
        '  <shape type="ply" id="ground">\n'
        '    <string name="filename" value="ground.ply"/>\n'
        '    <ref id="mat-ground" name="bsdf"/>\n'
        '  </shape>\n'
        '</scene>\n'
    )
    return xml


# -------------------------------------------------------------- ray tracing --

def arrival_deg(theta, phi, boresight_deg):
    """Cone angle and elevation of Sionna's arrival direction (zenith theta, azimuth phi)."""
    u = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))
    b = math.radians(boresight_deg)
    col = (-math.sin(b), math.cos(b), 0.0)
    cone = math.asin(max(-1.0, min(1.0, sum(x * y for x, y in zip(u, col)))))
    el = math.asin(max(-1.0, min(1.0, u[2])))
    return math.degrees(cone), math.degrees(el)


class Tracer:
    def __init__(self, scenario, xml):
        import numpy as np
        import sionna.rt as rt

        self.np = np
        self.rt = rt
        self.s = scenario
        self.scene = rt.load_scene(str(xml))
        self.scene.frequency = scenario["carrier_hz"]
        arr = rt.PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization="V")
        self.scene.tx_array = arr
        self.scene.rx_array = arr
        self.solver = rt.PathSolver()
        self.add_carrier_phase = None  # decided on the first LOS path
        self.dropped_double_bounce = 0

    def trace(self, tx, rx, v_tx, v_rx):
        """Paths of one tx -> rx pair: list of (a complex, tau, doppler, theta_r, phi_r, reflected)."""
        rt, np = self.rt, self.np
        for name in list(self.scene.transmitters) + list(self.scene.receivers):
            self.scene.remove(name)
        t = rt.Transmitter(name="tx", position=list(map(float, tx)))
        r = rt.Receiver(name="rx", position=list(map(float, rx)))
        t.velocity = list(map(float, v_tx))
        r.velocity = list(map(float, v_rx))
        self.scene.add(t)
        self.scene.add(r)
        p = self.solver(scene=self.scene, max_depth=1, los=True, specular_reflection=True,
                        diffuse_reflection=False, refraction=False, synthetic_array=True)
        a_re, a_im = p.a
        a = (np.array(a_re) + 1j * np.array(a_im)).reshape(-1)
        tau = np.array(p.tau).reshape(-1)
        fd = np.array(p.doppler).reshape(-1)
        th = np.array(p.theta_r).reshape(-1)
        ph = np.array(p.phi_r).reshape(-1)
        valid = np.array(p.valid).reshape(-1).astype(bool)
        inter = np.array(p.interactions).reshape(1, -1)
        out = []
        for i in range(a.size):
            if not valid[i] or tau[i] <= 0:
                continue
            reflected = int(inter[0, i]) != int(rt.constants.InteractionType.NONE)
            out.append((complex(a[i]), float(tau[i]), float(fd[i]), float(th[i]), float(ph[i]), reflected))
        return out

    def carrier(self, a, tau):
        """Return the gain including exp(-j 2 pi f_c tau), whichever convention Sionna used."""
        fc = self.s["carrier_hz"]
        rot = complex(math.cos(2 * math.pi * fc * tau), -math.sin(2 * math.pi * fc * tau))
        if self.add_carrier_phase is None:
            # A LOS coefficient of a free-space link is real positive without the
            # carrier phase and exp(-j 2 pi fc tau) times that with it.
            with_phase = abs(math.remainder(math.atan2((a / rot).imag, (a / rot).real), 2 * math.pi))
            without = abs(math.atan2(a.imag, a.real))
            self.add_carrier_phase = without < with_phase
            print(f"sionna_paths: Sionna gains {'exclude' if self.add_carrier_phase else 'include'}"
                  " the carrier phase; writing gains that include it", file=sys.stderr)
        return a * rot if self.add_carrier_phase else a

    def step(self, t):
        s = self.s
        lam = C / s["carrier_hz"]
        zero = [0.0, 0.0, 0.0]
        paths = []
        static = sorted(self.trace(s["ue"], s["gnb"], zero, zero), key=lambda x: x[5])
        for a, tau, fd, th, ph, refl in static:
            a = self.carrier(a, tau)
            az, el = arrival_deg(th, ph, s["boresight_deg"])
            paths.append(record("ground" if refl else "los", None, a, tau, fd, az, el))
        for tgt in s["targets"]:
            st = tgt["traj"].state_at(t)
            if st is None:
                continue
            pos, vel = st
            leg1 = self.trace(s["ue"], pos, zero, vel)
            leg2 = self.trace(pos, s["gnb"], vel, zero)
            k = math.sqrt(4 * math.pi * tgt["rcs_m2"]) / lam
            for a1, t1, f1, _, _, r1 in leg1:
                for a2, t2, f2, th, ph, r2 in leg2:
                    if r1 and r2:
                        self.dropped_double_bounce += 1
                        continue
                    kind = "ground-target" if r1 else ("target-ground" if r2 else "target")
                    a = self.carrier(a1, t1) * self.carrier(a2, t2) * k
                    az, el = arrival_deg(th, ph, s["boresight_deg"])
                    paths.append(record(kind, tgt["name"], a, t1 + t2, f1 + f2, az, el))
        return paths


def record(kind, target, a, tau, fd, az, el):
    return {
        "kind": kind,
        "target": target,
        "delay_s": tau,
        "doppler_hz": fd,
        "gain_re": a.real,
        "gain_im": a.imag,
        "power_db": 10 * math.log10(max(abs(a) ** 2, 1e-300)),
        "arrival_azimuth_deg": az,
        "arrival_elevation_deg": el,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", help="scenario TOML (isac-uav format)")
    ap.add_argument("-o", "--output", required=True, help="path file to write (JSON)")
    ap.add_argument("--dt", type=float, default=0.1, help="time step, s (default 0.1)")
    ap.add_argument("--ground-material", default="very_dry_ground",
                    help="ITU material of the ground plane (default very_dry_ground)")
    ap.add_argument("--margin-m", type=float, default=200.0, help="ground plane margin beyond the scene, m")
    args = ap.parse_args(argv)
    if not args.dt > 0:
        ap.error("--dt must be positive")
    s = load_scenario(args.scenario)
    with tempfile.TemporaryDirectory() as d:
        xml = write_ground_scene(Path(d), s["bounds"], args.ground_material, args.margin_m)
        tracer = Tracer(s, xml)
        n = int(math.ceil(s["last_occasion_s"] / args.dt))
        steps = []
        for i in range(n + 1):
            t = i * args.dt
            steps.append({"t_s": t, "paths": tracer.step(t)})
            if i % 50 == 0:
                print(f"sionna_paths: t = {t:.2f} s, {len(steps[-1]['paths'])} paths", file=sys.stderr)
    import sionna.rt as rt
    version = getattr(rt, "__version__", "unknown")
    out = {
        "format": "isac-uav-paths",
        "version": 1,
        "generator": f"tools/sionna_paths.py, sionna.rt {version}, ground {args.ground_material}, dt {args.dt} s",
        "carrier_hz": s["carrier_hz"],
        "steps": steps,
    }
    Path(args.output).write_text(json.dumps(out))
    print(f"sionna_paths: wrote {len(steps)} steps to {args.output}; "
          f"dropped {tracer.dropped_double_bounce} double-bounce echo paths", file=sys.stderr)


if __name__ == "__main__":
    main()
