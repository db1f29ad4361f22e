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
that a fault becomes an expert info and keeps the tree decoded up to it. A
fourth, built here (our E2AP vectors, pycrate for the rest), covers what a
run does not send: a report split in two indications, a message over 16K
(a fragmented E2AP octet string), extension additions of a newer peer
(skipped by length, noted), and a RAN function nobody named SM-SENS (left
alone).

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


def pdml(tshark: str, pcap: Path, *opts: str) -> list[ET.Element]:
    cmd = [tshark, "-n", "-X", f"lua_script:{PLUGIN}", *opts, "-r", str(pcap), "-T", "pdml"]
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
    view: dict = {"definitions": [], "triggers": [], "actions": [], "components": []}
    for proto in packet.findall("proto"):
        if proto.get("name") != "sm_sens":
            continue
        for d in children(proto, "sm_sens.def"):
            view["definitions"].append((show(d, "sm_sens.def.short_name"), show(d, "sm_sens.def.oid")))
        for c in children(proto, "sm_sens.component"):
            d, a = children(c, "sm_sens.def"), children(c, "sm_sens.action")
            mx = a and show(a[0], "sm_sens.action.max_detections")
            view["components"].append((
                (show(d[0], "sm_sens.def.short_name"), show(d[0], "sm_sens.def.oid")) if d else None,
                (int(show(a[0], "sm_sens.action.style")), None if mx is None else int(mx)) if a else None,
            ))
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
                "pair": None if show(h, "sm_sens.hdr.geometry.pair_id") is None
                else int(show(h, "sm_sens.hdr.geometry.pair_id")),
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
    names = ("sm_sens.malformed", "sm_sens.crc32.bad", "sm_sens.e2ap", "sm_sens.unknown_extension.expert")
    return [f.get("name") for f in packet.iter("field") if f.get("name") in names]


# --- the dump's view (`isac e2 dump`, Rust Debug text) ------------------------

FLOAT = r"(-?(?:inf|NaN|[0-9.e+-]+))"
DETECTION = re.compile(
    r"Detection \{ excess_range_m: " + FLOAT + r", range_rate_mps: " + FLOAT
    + r", azimuth_deg: " + FLOAT + r", elevation_deg: " + FLOAT + r", snr_db: " + FLOAT
    + r", power_db: " + FLOAT + r", range_bin: (\d+), doppler_bin: (\d+), resolution: "
    r"(None|Some\(CellResolution \{ sources: (\d+), residual_db: " + FLOAT + r" \}\)), hover: (true|false)"
    r"(?:, unfolded: (?:None|Some\(UnfoldedRate \{ range_rate_mps: " + FLOAT + r", fold: -?\d+, margin: " + FLOAT + r" \}\)))? \}"
)
HEADER = re.compile(
    r"IndicationHeader \{ schema_version: (\d+), node_id: \"([^\"]*)\", sequence: (\d+), "
    r"cpi: (\d+), sensor_time_s: " + FLOAT + r", wall_time_s: (None|Some\(" + FLOAT + r"\)), "
    r"handoff_unix_ns: (\d+), first_sequence: (\d+), part: (\d+), parts: (\d+),"
)
PAIR = re.compile(r"\}, pair: (None|Some\((\d+)\)), operating: ")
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
COMPONENT_REQUEST = re.compile(
    r"requestPart \(\d+ octets, SM-SENS\): RanFunctionDefinition \{ short_name: \"([^\"]*)\", oid: \"([^\"]*)\""
)
COMPONENT_RESPONSE = re.compile(
    r"responsePart \(\d+ octets, SM-SENS\): ActionDefinition \{ report_style: (\d+), "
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
            view = {"definitions": [], "triggers": [], "actions": [], "components": []}
            frames[int(m.group(1))] = view
            continue
        # A component's parts, as far as they decode as SM-SENS.
        if line.startswith("  E2nodeComponentConfigAddition "):
            view["components"].append([None, None])
        m = COMPONENT_REQUEST.search(line)
        if m:
            view["components"][-1][0] = (m.group(1), m.group(2))
        m = COMPONENT_RESPONSE.search(line)
        if m:
            view["components"][-1][1] = (int(m.group(1)), None if m.group(3) is None else int(m.group(3)))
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
            p = PAIR.search(line)
            assert p, f"no pair in the dump's header: {line}"
            view["header"]["pair"] = None if p.group(1) == "None" else int(p.group(2))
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
    for v in frames.values():
        v["components"] = [tuple(c) for c in v["components"] if c != [None, None]]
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
    # Our node's component configuration: its SM-SENS definition and default action.
    assert [v["components"] for v in want.values() if v["components"]] == [[(("SM-SENS", SM_SENS_OID), (1, None))]]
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


def test_capture_without_e2_setup_needs_the_preference(tshark, isac_bin, captures, tmp_path):
    pcap = captures["default"]
    want = dump(isac_bin, pcap)
    data = pcap.read_bytes()
    records = pcap_records(data)
    # Drop frame 1, the E2 Setup Request that named RAN function 1 SM-SENS.
    late = tmp_path / "late.pcap"
    late.write_bytes(data[:24] + data[records[1][0] - 16:])
    packets = pdml(tshark, late)
    assert len(packets) == len(want) - 1
    assert all(p.get("name") != "sm_sens" for pk in packets for p in pk.findall("proto"))
    packets = pdml(tshark, late, "-o", "sm_sens.assume:TRUE", "-o", "sm_sens.assume_id:1")
    shown = 0
    for k, packet in enumerate(packets):
        got, exp = plugin_view(packet), want[k + 2]
        got.pop("crc_good", None)
        if "message" in exp:
            shown += 1
            assert same(got["header"], exp["header"]) and same(got["message"], exp["message"]), f"frame {k + 2}"
    assert shown == sum("message" in v for v in want.values())


# --- a built capture: fragments, split parts, a newer peer's additions ----------


def write_pcap(path: Path, pdus: list[bytes]) -> None:
    """A pcap of exported-PDU records tagged `e2ap`, as `isac run` writes."""
    out = bytearray(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 262144, 252))
    for k, pdu in enumerate(pdus):
        rec = (struct.pack(">HH", 12, 4) + b"e2ap" + struct.pack(">HH4B", 20, 4, 127, 0, 0, 1)
               + struct.pack(">HH4B", 21, 4, 127, 0, 0, 2) + struct.pack(">HH", 0, 0) + pdu)
        out += struct.pack("<IIII", 1_800_000_000 + k, 0, len(rec), len(rec)) + rec
    path.write_bytes(bytes(out))


@pytest.fixture(scope="module")
def future_sens(tmp_path_factory):
    """docs/sm-sens.md's module as a newer peer might extend it: one more
    extension addition in Detection (after `unfolded`) and one in the
    indication header (whose root has none yet), compiled by pycrate."""
    import importlib.util

    asnproc = pytest.importorskip("pycrate_asn1c.asnproc", reason="pycrate is in tests/python/requirements.txt")
    text = (REPO / "docs" / "sm-sens.md").read_text()
    (block,) = re.findall(r"```asn1\n(.*?)```", text, re.S)
    block = block.replace("E2SM-SENS-IEs DEFINITIONS", "E2SM-SENS-Future-IEs DEFINITIONS")
    block, n1 = re.subn(r"(unfolded\s+UnfoldedRate OPTIONAL)", r"\1, futureTag INTEGER (0..255) OPTIONAL", block)
    block, n2 = re.subn(r"(operating\s+DetectorOperatingData,\n\s+\.\.\.)\n",
                        r"\1,\n    futureNote UTF8String OPTIONAL\n", block)
    assert (n1, n2) == (1, 1), "docs/sm-sens.md's Detection / IndicationHeader changed shape"
    asnproc.GLOBAL.clear()
    asnproc.compile_text(block)
    out = tmp_path_factory.mktemp("future_sens") / "future_sens_mod.py"
    asnproc.generate_modules(asnproc.PycrateGenerator, str(out))
    asnproc.GLOBAL.clear()
    spec = importlib.util.spec_from_file_location("future_sens_mod", out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.E2SM_SENS_Future_IEs


def f64(x: float) -> bytes:
    return struct.pack(">d", x)


@pytest.fixture(scope="module")
def built_capture(future_sens, tmp_path_factory) -> Path:
    """E2 Setup (SM-SENS as id 1), a subscription and an indication from our
    E2AP vectors; one report split in two indications whose first message
    (300 detections, over 16K) is a fragmented E2AP octet string, built by
    pycrate with the newer module's additions; and our vectors' large
    indication of RAN function 4095, which nobody named SM-SENS."""
    import json

    e2ap = pytest.importorskip("pycrate_asn1dir.E2AP", reason="pycrate is in tests/python/requirements.txt")
    from test_e2ap_pycrate import denorm, example

    vec = tmp_path_factory.mktemp("built_vectors")
    example("write", str(vec))
    expected = json.loads((vec / "expected.json").read_text())
    hdr_t = future_sens.E2SM_SENS_IndicationHeader
    msg_t = future_sens.E2SM_SENS_IndicationMessage
    v3 = lambda x, y, z: {"x": f64(x), "y": f64(y), "z": f64(z)}
    operating = {k: f64(0.5 + i) for i, k in enumerate((
        "notchHalfwidth", "pfaNominal", "rangeResolution", "rangeBin", "rangeRateResolution",
        "rangeRateBin", "rangeGateMin", "rangeGateMax", "sigmaRange", "sigmaRangeRate",
        "sigmaAzimuth", "sigmaElevation"))}
    operating |= {"arrayRows": 2, "arrayColumns": 4, "arraySpacing": f64(0.045), "arrayWavelength": f64(0.09),
                  "nms": {"rangeBins": 3, "dopplerBins": 2, "rule": "lobe", "lobeMargin": f64(6.5)}}

    def header(part: int) -> bytes:
        v = {"schemaVersion": 2, "nodeId": "gnb-future", "sequence": 2**33 + 5, "cpiIndex": 41,
             "sensorTime": f64(26.555), "wallTime": f64(1.8e9 + 0.25), "handoffTime": 2**62 + 1,
             "firstSequence": 2**33, "part": part, "parts": 2,
             "geometry": {"gnb": v3(-75, 0, 10), "ue": v3(55, 0, 1.5), "boresight": v3(1, 0, 0),
                          "columnAxis": v3(-0.0, 1, 0), "rowAxis": v3(0, 0, 1)},
             "operating": operating, "futureNote": "from a newer node"}
        if part == 1:
            v["geometry"]["pairId"] = 3
        hdr_t.set_val(v)
        return hdr_t.to_aper()

    def detection(k: int) -> dict:
        d = {"excessRange": f64(2.0 + 0.8 * k), "rangeRate": f64(-4.0 + 0.027 * k),
             "azimuth": f64(-60.0 + 0.4 * k), "elevation": f64(80.0 - 0.25 * k),
             "snr": f64(10.0 + (k % 17)), "power": f64(-90.0 + 0.2 * k),
             "rangeBin": 7 * k, "dopplerBin": k % 128}
        if k % 3 == 0:
            d["resolution"] = {"sources": 1 + k % 4, "residual": f64(-0.125 * k)}
        if k % 5 == 0:
            d["futureTag"] = k % 256
        return d

    msg_t.set_val(("detections", {"crossers": 4000, "dropped": 1, "detections": [detection(k) for k in range(300)]}))
    big = msg_t.to_aper()
    assert len(big) > 16384, len(big)
    msg_t.set_val(("detections", {"crossers": 4000, "dropped": 1, "detections": [detection(k) for k in range(300, 303)]}))
    small = msg_t.to_aper()

    pdu = e2ap.E2AP_PDU_Descriptions.E2AP_PDU

    def indication(h: bytes, m: bytes) -> bytes:
        v = denorm(expected["ricindication"])
        for ie in v[1]["value"][1]["protocolIEs"]:
            if ie["id"] == 25:
                ie["value"] = ("RICindicationHeader", h)
            elif ie["id"] == 26:
                ie["value"] = ("RICindicationMessage", m)
        pdu.set_val(v)
        return pdu.to_aper()

    read = lambda name: (vec / f"{name}.aper").read_bytes()
    pdus = [read("e2setup_request"), read("ricsubscription_request"), read("ricindication"),
            indication(header(0), big), indication(header(1), small), read("ricindication_large")]
    path = tmp_path_factory.mktemp("built") / "built.pcap"
    write_pcap(path, pdus)
    return path


def test_plugin_on_fragments_splits_and_newer_additions(tshark, isac_bin, built_capture):
    want = dump(isac_bin, built_capture)
    packets = {frame_number(p): p for p in pdml(tshark, built_capture)}
    assert sorted(packets) == sorted(want) == [1, 2, 3, 4, 5, 6]
    for n, packet in packets.items():
        got = plugin_view(packet)
        got.pop("crc_good", None)
        assert same(got, want[n]), f"frame {n}:\n plugin {got}\n dump   {want[n]}"
    assert want[2]["actions"] == [(1, 200)]
    big, small = want[4]["message"], want[5]["message"]
    assert len(big["detections"]) == 300 and len(small["detections"]) == 3
    assert (want[4]["header"]["part"], want[5]["header"]["part"], want[5]["header"]["parts"]) == (0, 1, 2)
    # A several-UE report's pairId: decoded by the plugin as the dump does.
    assert (want[4]["header"]["pair"], want[5]["header"]["pair"]) == (None, 3)
    # The newer peer's additions: skipped by length, each said so (60
    # and 1 detections with futureTag, one header each with futureNote).
    for n, unknown in ((4, 60 + 1), (5, 1 + 1)):
        names = experts(packets[n])
        assert names == ["sm_sens.unknown_extension.expert"] * unknown, (n, names)
    # RAN function 4095 was never named SM-SENS: no SM-SENS tree.
    assert [p for p in packets[6].findall("proto") if p.get("name") == "sm_sens"] == []
    assert all(experts(packets[n]) == [] for n in (1, 2, 3, 6))
