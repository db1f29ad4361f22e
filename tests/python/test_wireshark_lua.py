"""tools/wireshark/sm_sens.lua (the SM-SENS Wireshark plugin) against `isac e2 dump`.

Two real captures (`isac run scenarios/paper-3uav.toml --e2 tcp`, once with
the default detector and once with `detector.resolve = angle`, whose
detections carry the `resolution` extension addition) are dissected by
tshark with the plugin (`-T pdml`) and decoded by `isac e2 dump` (our Rust
codec, the authority for the bits). For every frame the SM-SENS payloads the
plugin shows must be the ones the dump shows: the RAN function definition
of E2 Setup, the event trigger and action definition of the subscription,
and per indication the header (node, sequence, CPI, part / parts, sensor
time) and message (crossers, dropped, every detection with all its fields
and its resolution, or the end-of-stream totals). Reals are compared bit for
bit: PDML carries each Float64's 8 octets, the dump prints the shortest
decimal that round-trips. Every crc32 must check.

A third capture, the first one with two payload octets overwritten, checks
that a fault becomes an expert info and keeps the tree decoded up to it.

tshark missing: the test skips saying so, except under CI (env CI set),
where it fails (.ci/run installs tshark).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import struct
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PLUGIN = REPO / "tools" / "wireshark" / "sm_sens.lua"
SCENARIO = REPO / "scenarios" / "paper-3uav.toml"
SM_SENS_OID = "2.25.324070324850244979757781816842768680485"
DET_FLOATS = ["excess_range", "range_rate", "azimuth", "elevation", "snr", "power"]


@pytest.fixture(scope="module")
def tshark() -> str:
    path = shutil.which("tshark")
    if path is None:
        msg = "tshark is not installed (apt-get install -y tshark; .ci/run installs it)"
        if os.environ.get("CI"):
            pytest.fail(msg, pytrace=False)
        pytest.skip(msg)
    return path


def run_capture(isac_bin: Path, out: Path, *sets: str) -> Path:
    cmd = [str(isac_bin), "run", str(SCENARIO), "--e2", "tcp", "--out", str(out), "-q"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, f"`{' '.join(cmd)}` failed:\n{proc.stderr}"
    pcap = out / "e2.pcap"
    assert pcap.is_file(), f"{pcap} not written"
    return pcap


@pytest.fixture(scope="module")
def captures(isac_bin: Path, tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("wireshark_lua")
    return {
        "default": run_capture(isac_bin, d / "default"),
        "resolve": run_capture(isac_bin, d / "resolve", "detector.resolve=angle"),
    }


# --- the plugin's view (PDML) ------------------------------------------------


def pdml(tshark: str, pcap: Path) -> list[ET.Element]:
    cmd = [tshark, "-n", "-X", f"lua_script:{PLUGIN}", "-r", str(pcap), "-T", "pdml"]
    proc = subprocess.run(cmd, capture_output=True, timeout=600)
    # Stock E2AP's misreadings of SM-SENS as E2SM-KPM can show arbitrary octets.
    out, err = (b.decode("utf-8", errors="replace") for b in (proc.stdout, proc.stderr))
    assert proc.returncode == 0, f"`{' '.join(cmd)}` failed:\n{err}"
    assert "Lua Error" not in out + err, err
    return ET.fromstring(out).findall("packet")


def frame_number(packet: ET.Element) -> int:
    for f in packet.iter("field"):
        if f.get("name") == "frame.number":
            return int(f.get("show"))
    raise AssertionError("packet without frame.number")


def first(el: ET.Element, name: str) -> ET.Element | None:
    for f in el.iter("field"):
        if f.get("name") == name:
            return f
    return None


def show(el: ET.Element, name: str):
    f = first(el, name)
    return None if f is None else f.get("show")


def real(f: ET.Element) -> float:
    raw = bytes.fromhex(f.get("value"))
    assert len(raw) == 8, f"{f.get('name')}: {len(raw)} octets"
    return struct.unpack(">d", raw)[0]


def children(el: ET.Element, name: str) -> list[ET.Element]:
    return [f for f in el.findall("field") if f.get("name") == name]


def plugin_view(packet: ET.Element) -> dict:
    """The SM-SENS content of one frame as the plugin shows it."""
    view: dict = {"definitions": [], "triggers": [], "actions": []}
    for proto in packet.findall("proto"):
        if proto.get("name") != "sm_sens":
            continue
        for d in children(proto, "sm_sens.def"):
            view["definitions"].append((show(d, "sm_sens.def.short_name"), show(d, "sm_sens.def.oid")))
        for t in children(proto, "sm_sens.trigger"):
            view["triggers"].append(t.get("showname").split(": ", 1)[1].split(" ")[0])
        for a in children(proto, "sm_sens.action"):
            mx = show(a, "sm_sens.action.max_detections")
            view["actions"].append((int(show(a, "sm_sens.action.style")), None if mx is None else int(mx)))
        for h in children(proto, "sm_sens.hdr"):
            wall = first(h, "sm_sens.hdr.wall_time")
            view["header"] = {
                "schema_version": int(show(h, "sm_sens.hdr.schema_version")),
                "node_id": show(h, "sm_sens.hdr.node_id"),
                "sequence": int(show(h, "sm_sens.hdr.sequence")),
                "cpi": int(show(h, "sm_sens.hdr.cpi")),
                "sensor_time_s": real(first(h, "sm_sens.hdr.sensor_time")),
                "wall_time_s": None if wall is None else real(wall),
                "handoff_unix_ns": int(show(h, "sm_sens.hdr.handoff_time")),
                "first_sequence": int(show(h, "sm_sens.hdr.first_sequence")),
                "part": int(show(h, "sm_sens.hdr.part")),
                "parts": int(show(h, "sm_sens.hdr.parts")),
            }
        for m in children(proto, "sm_sens.msg"):
            crc = show(m, "sm_sens.msg.crc32.good")
            view["crc_good"] = None if crc is None else crc in ("1", "True", "true")
            if m.get("show") == "0":
                dets = []
                for d in children(m, "sm_sens.det"):
                    det = {k: real(first(d, f"sm_sens.det.{k}")) for k in DET_FLOATS}
                    det["range_bin"] = int(show(d, "sm_sens.det.range_bin"))
                    det["doppler_bin"] = int(show(d, "sm_sens.det.doppler_bin"))
                    res = first(d, "sm_sens.det.resolution")
                    det["resolution"] = None if res is None else (
                        int(show(res, "sm_sens.det.resolution.sources")),
                        real(first(res, "sm_sens.det.resolution.residual")),
                    )
                    dets.append(det)
                assert int(show(m, "sm_sens.msg.count")) == len(dets)
                view["message"] = {
                    "kind": "detections",
                    "crossers": int(show(m, "sm_sens.msg.crossers")),
                    "dropped": int(show(m, "sm_sens.msg.dropped")),
                    "detections": dets,
                }
            else:
                view["message"] = {
                    "kind": "endOfStream",
                    "next_sequence": int(show(m, "sm_sens.eos.next_sequence")),
                    "reports": int(show(m, "sm_sens.eos.reports")),
                    "lost_cpis": int(show(m, "sm_sens.eos.lost_cpis")),
                }
    return view


def experts(packet: ET.Element) -> list[str]:
    """The plugin's expert infos in a frame (their abbreviations)."""
    return [f.get("name") for f in packet.iter("field") if (f.get("name") or "").startswith("sm_sens.")
            and f.get("name") in ("sm_sens.malformed", "sm_sens.crc32.bad", "sm_sens.e2ap",
                                  "sm_sens.unknown_extension.expert")]


# --- the dump's view (`isac e2 dump`, Rust Debug text) ------------------------

FLOAT = r"(-?(?:inf|NaN|[0-9.e+-]+))"
DETECTION = re.compile(
    r"Detection \{ excess_range_m: " + FLOAT + r", range_rate_mps: " + FLOAT
    + r", azimuth_deg: " + FLOAT + r", elevation_deg: " + FLOAT + r", snr_db: " + FLOAT
    + r", power_db: " + FLOAT + r", range_bin: (\d+), doppler_bin: (\d+), resolution: "
    r"(None|Some\(CellResolution \{ sources: (\d+), residual_db: " + FLOAT + r" \}\)) \}"
)
HEADER = re.compile(
    r"IndicationHeader \{ schema_version: (\d+), node_id: \"([^\"]*)\", sequence: (\d+), "
    r"cpi: (\d+), sensor_time_s: " + FLOAT + r", wall_time_s: (None|Some\(" + FLOAT + r"\)), "
    r"handoff_unix_ns: (\d+), first_sequence: (\d+), part: (\d+), parts: (\d+),"
)
DETECTIONS = re.compile(r"message \(\d+ octets, SM-SENS\): Detections \{ crossers: (\d+), dropped: (\d+), ")
EOS = re.compile(r"EndOfStream \{ next_sequence: (\d+), reports: (\d+), lost_cpis: (\d+) \}")
DEFINITION = re.compile(
    r"ranFunctionDefinition \(\d+ octets, SM-SENS\): RanFunctionDefinition \{ short_name: \"([^\"]*)\", oid: \"([^\"]*)\""
)
TRIGGER = re.compile(r"ricEventTriggerDefinition \(\d+ octets, SM-SENS\): (\w+)")
ACTION = re.compile(
    r"ricActionDefinition \(\d+ octets, SM-SENS\): ActionDefinition \{ report_style: (\d+), "
    r"max_detections_per_indication: (None|Some\((\d+)\)) \}"
)


def dump(isac_bin: Path, pcap: Path) -> dict[int, dict]:
    cmd = [str(isac_bin), "e2", "dump", str(pcap)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, f"`{' '.join(cmd)}` failed:\n{proc.stderr}"
    frames: dict[int, dict] = {}
    view: dict = {}
    for line in proc.stdout.splitlines():
        m = re.match(r"frame (\d+) ", line)
        if m:
            view = {"definitions": [], "triggers": [], "actions": []}
            frames[int(m.group(1))] = view
            continue
        for m in DEFINITION.finditer(line):
            view["definitions"].append((m.group(1), m.group(2)))
        for m in TRIGGER.finditer(line):
            view["triggers"].append({"EveryCpi": "everyCpi"}.get(m.group(1), m.group(1)))
        for m in ACTION.finditer(line):
            view["actions"].append((int(m.group(1)), None if m.group(3) is None else int(m.group(3))))
        m = HEADER.search(line)
        if m:
            view["header"] = {
                "schema_version": int(m.group(1)),
                "node_id": m.group(2),
                "sequence": int(m.group(3)),
                "cpi": int(m.group(4)),
                "sensor_time_s": float(m.group(5)),
                "wall_time_s": None if m.group(6) == "None" else float(m.group(7)),
                "handoff_unix_ns": int(m.group(8)),
                "first_sequence": int(m.group(9)),
                "part": int(m.group(10)),
                "parts": int(m.group(11)),
            }
        m = DETECTIONS.search(line)
        if m:
            dets = []
            for d in DETECTION.finditer(line):
                det = {k: float(d.group(i + 1)) for i, k in enumerate(DET_FLOATS)}
                det["range_bin"] = int(d.group(7))
                det["doppler_bin"] = int(d.group(8))
                det["resolution"] = None if d.group(9) == "None" else (int(d.group(10)), float(d.group(11)))
                dets.append(det)
            assert line.count("Detection {") == len(dets), f"unparsed detection in: {line}"
            view["message"] = {
                "kind": "detections",
                "crossers": int(m.group(1)),
                "dropped": int(m.group(2)),
                "detections": dets,
            }
        m = EOS.search(line)
        if m:
            view["message"] = {
                "kind": "endOfStream",
                "next_sequence": int(m.group(1)),
                "reports": int(m.group(2)),
                "lost_cpis": int(m.group(3)),
            }
    return frames


def same_real(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return struct.pack(">d", a) == struct.pack(">d", b)


def same(a, b) -> bool:
    """Equal, reals bit for bit (the sign of zero included)."""
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, float) and isinstance(b, float) and same_real(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


# --- the tests ----------------------------------------------------------------


@pytest.mark.parametrize("name", ["default", "resolve"])
def test_plugin_shows_what_the_dump_decodes(tshark, isac_bin, captures, name):
    pcap = captures[name]
    want = dump(isac_bin, pcap)
    packets = pdml(tshark, pcap)
    assert len(packets) == len(want), f"tshark reads {len(packets)} frames, the dump {len(want)}"
    indications = detections = resolved = 0
    for packet in packets:
        n = frame_number(packet)
        got = plugin_view(packet)
        exp = want[n]
        got_crc = got.pop("crc_good", None)
        assert same(got, exp), f"frame {n}:\n plugin {got}\n dump   {exp}"
        assert experts(packet) == [], f"frame {n}: {experts(packet)}"
        if "message" in exp:
            indications += 1
            # Our node seals every indication message (docs/sm-sens.md "Integrity").
            assert got_crc is True, f"frame {n}: crc32 {got_crc}"
            for d in exp["message"].get("detections", []):
                detections += 1
                resolved += d["resolution"] is not None
    # The whole run: E2 Setup named SM-SENS, one subscription, one
    # indication per CPI plus the end of stream, with detections in them.
    assert sum(len(v["definitions"]) for v in want.values()) == 1
    assert any(v["definitions"] == [("SM-SENS", SM_SENS_OID)] for v in want.values())
    assert sum(v["triggers"] == ["everyCpi"] for v in want.values()) == 1
    assert indications >= 10 and detections >= 10, (indications, detections)
    if name == "resolve":
        assert resolved > 0, "no detection with a resolution addition"
    else:
        assert resolved == 0


def pcap_records(data: bytes) -> list[tuple[int, int]]:
    """(offset of the record's data, length) of each record of a pcap file."""
    out, pos = [], 24
    while pos + 16 <= len(data):
        incl = struct.unpack_from("<I", data, pos + 8)[0]
        out.append((pos + 16, incl))
        pos += 16 + incl
    return out


def test_faults_become_expert_infos(tshark, captures, tmp_path):
    pcap = captures["default"]
    packets = {frame_number(p): p for p in pdml(tshark, pcap)}
    # Two indications with detections: in the first overwrite the detection
    # count (it then claims more detections than fit), in the second one
    # octet of the crc32.
    frames = [n for n, p in sorted(packets.items())
              if first(p, "sm_sens.det") is not None and first(p, "sm_sens.msg.crc32") is not None][:2]
    assert len(frames) == 2
    data = bytearray(pcap.read_bytes())
    records = pcap_records(bytes(data))
    count_pos = int(first(packets[frames[0]], "sm_sens.msg.count").get("pos"))
    data[records[frames[0] - 1][0] + count_pos] = 0x0F
    crc_pos = int(first(packets[frames[1]], "sm_sens.msg.crc32").get("pos"))
    data[records[frames[1] - 1][0] + crc_pos] ^= 0xFF
    bad = tmp_path / "bad.pcap"
    bad.write_bytes(bytes(data))
    after = {frame_number(p): p for p in pdml(tshark, bad)}
    assert len(after) == len(packets)
    # The count fault: expert info, the header still decoded.
    p0 = after[frames[0]]
    assert experts(p0) == ["sm_sens.malformed"], experts(p0)
    assert show(p0, "sm_sens.hdr.sequence") == show(packets[frames[0]], "sm_sens.hdr.sequence")
    # The crc fault: decoded in full, the mismatch flagged.
    p1 = after[frames[1]]
    assert experts(p1) == ["sm_sens.crc32.bad"], experts(p1)
    assert plugin_view(p1)["crc_good"] is False
    assert len(children(first(p1, "sm_sens.msg"), "sm_sens.det")) == len(
        children(first(packets[frames[1]], "sm_sens.msg"), "sm_sens.det"))
    # Every other frame as before.
    for n in after:
        if n not in frames:
            assert same(plugin_view(after[n]), plugin_view(packets[n])), f"frame {n}"
