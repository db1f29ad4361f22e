"""SM-SENS: our service-model codec (crates/isac-e2/src/smsens.rs) against
pycrate compiling the ASN.1 module as docs/sm-sens.md publishes it.

The module is taken from the document's ```asn1 block, so the document, our
hand-written APER and an independent APER codec must all agree. Two
directions:

1. Every SM-SENS type we emit (`e2_vectors sens-write`) decodes in pycrate to
   the values we meant (`sens_expected.json`, in the shape of pycrate's
   `get_val()`), and pycrate re-encodes it byte-identically.
2. Values built here, independently of our samples, and encoded by pycrate
   decode in ours (`e2_vectors sens-decode`) to the same values, and our
   re-encode is byte-identical to pycrate's bytes.

The indication message's `crc32` extension addition is checked with zlib's
CRC-32 both ways: the CRC in our sealed vectors equals zlib's over the
header vector and pycrate's encoding of the message without the addition,
and messages sealed here (zlib over pycrate's encodings) pass our check
(`e2_vectors sens-verify`), and fail it with one header octet changed.
"""

from __future__ import annotations

import importlib.util
import json
import random
import re
import struct
import zlib
from pathlib import Path

import pytest

from test_e2ap_pycrate import REPO, example, norm

asnproc = pytest.importorskip("pycrate_asn1c.asnproc", reason="pycrate is in tests/python/requirements.txt")


@pytest.fixture(scope="module")
def sens(tmp_path_factory):
    """The E2SM-SENS-IEs module, compiled by pycrate from docs/sm-sens.md."""
    text = (REPO / "docs" / "sm-sens.md").read_text()
    blocks = re.findall(r"```asn1\n(.*?)```", text, re.S)
    assert len(blocks) == 1, "docs/sm-sens.md must hold exactly one ```asn1 block"
    asnproc.compile_text(blocks[0])
    out = tmp_path_factory.mktemp("smsens") / "smsens_mod.py"
    asnproc.generate_modules(asnproc.PycrateGenerator, str(out))
    spec = importlib.util.spec_from_file_location("smsens_mod", out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.E2SM_SENS_IEs


def asn_type(sens, name: str):
    return getattr(sens, name.replace("-", "_"))


@pytest.fixture(scope="module")
def vectors(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sens_vectors")
    example("sens-write", str(out))
    return out


def test_pycrate_decodes_every_sm_sens_type_we_emit(sens, vectors):
    expected = json.loads((vectors / "sens_expected.json").read_text())
    types = {e["type"] for e in expected.values()}
    assert len(types) == 5, types
    for name, e in expected.items():
        t = asn_type(sens, e["type"])
        ours = (vectors / f"{name}.aper").read_bytes()
        t.from_aper(ours)
        assert norm(t.get_val()) == e["value"], name
        assert t.to_aper() == ours, f"{name}: pycrate re-encodes differently"


def without_crc(value):
    """A message value (pycrate shape) with its crc32 addition left out."""
    alternative, inner = value
    return (alternative, {k: v for k, v in inner.items() if k != "crc32"})


def test_our_crc32_is_zlibs_over_header_and_the_root_message(sens, vectors):
    expected = json.loads((vectors / "sens_expected.json").read_text())
    sealed = {n: e for n, e in expected.items() if "sealedFor" in e}
    assert len(sealed) == 2, sorted(sealed)
    msg = asn_type(sens, "E2SM-SENS-IndicationMessage")
    for name, e in sealed.items():
        header = (vectors / f"{e['sealedFor']}.aper").read_bytes()
        msg.from_aper((vectors / f"{name}.aper").read_bytes())
        value = msg.get_val()
        carried = value[1]["crc32"]
        msg.set_val(without_crc(value))
        assert zlib.crc32(header + msg.to_aper()) == carried, name


def f64(x: float) -> bytes:
    return struct.pack(">d", x)


def independent_values():
    """Values of every type, not derived from our samples."""
    rng = random.Random(7)
    vec = lambda: {"x": f64(rng.uniform(-500, 500)), "y": f64(rng.uniform(-500, 500)), "z": f64(rng.uniform(0, 120))}
    operating = {k: f64(rng.uniform(1e-4, 300)) for k in (
        "notchHalfwidth", "pfaNominal", "rangeResolution", "rangeBin", "rangeRateResolution",
        "rangeRateBin", "rangeGateMin", "rangeGateMax", "sigmaRange", "sigmaRangeRate",
        "sigmaAzimuth", "sigmaElevation")}
    operating |= {"arrayRows": 3, "arrayColumns": 16, "arraySpacing": f64(0.05), "arrayWavelength": f64(0.1)}
    header = {
        "schemaVersion": 9, "nodeId": "gNB-pycrate-\u00e9", "sequence": 2**40 + 3, "cpiIndex": 77,
        "sensorTime": f64(49.28), "handoffTime": 2**63 + 11, "firstSequence": 0, "part": 2, "parts": 3,
        "geometry": {"gnb": vec(), "ue": vec(), "boresight": vec(), "columnAxis": vec(), "rowAxis": vec()},
        "operating": operating,
    }
    dets = [{
        "excessRange": f64(rng.uniform(2, 250)), "rangeRate": f64(rng.uniform(-4.5, 4.5)),
        "azimuth": f64(rng.uniform(-60, 60)), "elevation": f64(rng.uniform(0, 80)),
        "snr": f64(rng.uniform(10, 40)), "power": f64(rng.uniform(-90, -20)),
        "rangeBin": rng.randrange(0, 2**32), "dopplerBin": rng.randrange(0, 128),
    } for _ in range(5)]
    return [
        ("E2SM-SENS-RANfunction-Definition", {
            "ranFunction-Name": {"ranFunction-ShortName": "SENS-B", "ranFunction-E2SM-OID": "1.3.6.1.4.1.99999.1",
                                 "ranFunction-Description": "independent"},
            "ric-EventTriggerStyle-List": [{"ric-Style-Type": 1, "ric-Style-Name": "every CPI"},
                                           {"ric-Style-Type": 255, "ric-Style-Name": "x"}],
            "ric-ReportStyle-List": [{"ric-Style-Type": 0, "ric-Style-Name": "per-CPI"}],
        }),
        ("E2SM-SENS-EventTriggerDefinition", ("everyCpi", 0)),
        ("E2SM-SENS-ActionDefinition", {"ric-Style-Type": 200, "maxDetectionsPerIndication": 1}),
        ("E2SM-SENS-IndicationHeader", header),
        ("E2SM-SENS-IndicationHeader", header | {"wallTime": f64(1.7e9 + 0.5)}),
        # The extension addition `nms`, which a reader of the root alone skips.
        ("E2SM-SENS-IndicationHeader", header | {"operating": operating | {"nms": {
            "rangeBins": 9, "dopplerBins": 2**32 - 1, "rule": "greedy", "lobeMargin": f64(0.0)}}}),
        ("E2SM-SENS-IndicationHeader", header | {"operating": operating | {"nms": {
            "rangeBins": 0, "dopplerBins": 3, "rule": "lobe", "lobeMargin": f64(4.5)}}}),
        # The extension addition `pairId` of the geometry (a multi-UE scene's pair).
        ("E2SM-SENS-IndicationHeader", header | {"geometry": header["geometry"] | {"pairId": 1}}),
        ("E2SM-SENS-IndicationHeader", header | {"geometry": header["geometry"] | {"pairId": 64},
                                                 "operating": operating | {"rangeRateInterval": f64(9.03)}}),
        ("E2SM-SENS-IndicationMessage", ("detections", {"crossers": 2**64 - 1, "dropped": 4, "detections": dets})),
        ("E2SM-SENS-IndicationMessage", ("endOfStream", {"nextSequence": 1, "reports": 0, "lostCpis": 0})),
        # The extension addition `resolution` of a detection.
        ("E2SM-SENS-IndicationMessage", ("detections", {"crossers": 3, "dropped": 0, "detections": [
            dets[0] | {"resolution": {"sources": 3, "residual": f64(-1.5)}}, dets[1],
            dets[2] | {"resolution": {"sources": 1, "residual": f64(12.0)}}]})),
        # The extension addition `hover` of a detection, alone and beside `resolution`.
        ("E2SM-SENS-IndicationMessage", ("detections", {"crossers": 1, "dropped": 0, "detections": [
            dets[3] | {"hover": True}, dets[4] | {"resolution": {"sources": 2, "residual": f64(0.5)}, "hover": True}]})),
        # The extension addition `unfolded` of a detection, alone and beside `resolution`, its fold at the bounds.
        ("E2SM-SENS-IndicationMessage", ("detections", {"crossers": 1, "dropped": 0, "detections": [
            dets[3] | {"unfolded": {"rangeRate": f64(-22.6), "fold": -32768, "margin": f64(0.75)}},
            dets[4] | {"resolution": {"sources": 1, "residual": f64(2.0)},
                       "unfolded": {"rangeRate": f64(13.9), "fold": 32767, "margin": f64(1.0)}}]})),
        # The extension addition `crc32` (any value decodes; the check is
        # test_messages_sealed_here_pass_our_integrity_check's).
        ("E2SM-SENS-IndicationMessage", ("detections", {"crossers": 0, "dropped": 0, "detections": dets[:2],
                                                        "crc32": 2**32 - 1})),
        ("E2SM-SENS-IndicationMessage", ("endOfStream", {"nextSequence": 2**64 - 1, "reports": 3, "lostCpis": 2,
                                                         "crc32": 0x1234})),
    ]


def seal(sens, header_value, message_value):
    """(header octets, message value with zlib's crc32), both by pycrate."""
    h = asn_type(sens, "E2SM-SENS-IndicationHeader")
    h.set_val(header_value)
    header = h.to_aper()
    m = asn_type(sens, "E2SM-SENS-IndicationMessage")
    m.set_val(message_value)
    alternative, inner = message_value
    return header, (alternative, inner | {"crc32": zlib.crc32(header + m.to_aper())})


def test_messages_sealed_here_pass_our_integrity_check(sens, tmp_path):
    values = independent_values()
    header = next(v for t, v in values if t == "E2SM-SENS-IndicationHeader")
    messages = [without_crc(v) for t, v in values if t == "E2SM-SENS-IndicationMessage"]
    assert len(messages) >= 2
    m = asn_type(sens, "E2SM-SENS-IndicationMessage")
    for i, message in enumerate(messages):
        header_octets, sealed = seal(sens, header, message)
        m.set_val(sealed)
        hf, mf = tmp_path / f"h{i}.aper", tmp_path / f"m{i}.aper"
        hf.write_bytes(header_octets)
        mf.write_bytes(m.to_aper())
        got = json.loads(example("sens-verify", str(hf), str(mf)))
        assert got == {"ok": True}, f"#{i}: {got}"
        # One header octet changed: the CRC no longer matches.
        hf.write_bytes(header_octets[:-1] + bytes([header_octets[-1] ^ 0x01]))
        got = json.loads(example("sens-verify", str(hf), str(mf)))
        assert not got["ok"] and "crc32" in got["error"], f"#{i}: {got}"


def test_we_decode_what_pycrate_encodes(sens, tmp_path):
    for i, (type_name, value) in enumerate(independent_values()):
        t = asn_type(sens, type_name)
        t.set_val(value)
        theirs = t.to_aper()
        f = tmp_path / f"v{i}.aper"
        f.write_bytes(theirs)
        got = json.loads(example("sens-decode", type_name, str(f)))[str(f)]
        assert got["ok"], f"{type_name} #{i}: {got.get('error')}"
        assert got["value"] == norm(value), f"{type_name} #{i}"
        assert got["reencoded"] == theirs.hex(), f"{type_name} #{i}: our re-encode differs"
