"""E2AP: our codec (crates/isac-e2) against pycrate's E2AP module.

pycrate (PyPI, pure Python) ships an APER codec of a recent E2AP
(`pycrate_asn1dir.E2AP`, whose root message definitions match v2.03 for the
subset we use). Two directions:

1. Every PDU type we emit (`e2_vectors write`) decodes in pycrate to the
   values we meant (`expected.json`, in the shape of pycrate's `get_val()`),
   and pycrate re-encodes it byte-identically.
2. PDUs built and encoded by pycrate from independent values decode in ours
   (`e2_vectors decode`) to the same values, and our re-encode is
   byte-identical to pycrate's bytes.

Known pycrate 0.8.1 limitation: it cannot decode a ProtocolIE that follows
an open type longer than 16 KiB (a fragmented length), e.g. RICcallProcessID
after a large RICindicationMessage, though it encodes one identically to us.
For that vector we compare pycrate's encoding of our values with our bytes.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

E2AP = pytest.importorskip("pycrate_asn1dir.E2AP", reason="pycrate is in tests/python/requirements.txt")
PDU = E2AP.E2AP_PDU_Descriptions.E2AP_PDU

REPO = Path(__file__).resolve().parents[2]
#: Vectors pycrate cannot decode (see the module docstring), name -> reason.
PYCRATE_DECODE_LIMITS = {"ricindication_large": "IE after a fragmented open type"}


def example(*args: str) -> str:
    # $ISAC_E2_VECTORS: an already built example binary (CI passes the test
    # build's); otherwise cargo builds and runs it.
    built = os.environ.get("ISAC_E2_VECTORS")
    if built:
        cmd = [built, *args]
    else:
        cmd = ["cargo", "run", "--quiet", "--release", "-p", "isac-e2",
               "--example", "e2_vectors", "--", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, f"`{' '.join(cmd)}` failed:\n{proc.stderr}"
    return proc.stdout


def norm(v):
    """pycrate value -> our JSON shape (tuples as lists, octets as 'hex:..')."""
    if isinstance(v, (bytes, bytearray)):
        return "hex:" + bytes(v).hex()
    if isinstance(v, (tuple, list)):
        return [norm(x) for x in v]
    if isinstance(v, dict):
        return {k: norm(x) for k, x in v.items()}
    return v


def denorm(v):
    """Our JSON shape -> a pycrate value (CHOICE / BIT STRING pairs as tuples)."""
    if isinstance(v, str) and v.startswith("hex:"):
        return bytes.fromhex(v[4:])
    if isinstance(v, list):
        if len(v) == 2 and isinstance(v[0], str) and not v[0].startswith("hex:"):
            return (v[0], denorm(v[1]))
        if len(v) == 2 and all(isinstance(x, int) for x in v):
            return (v[0], v[1])  # BIT STRING (value, length)
        return [denorm(x) for x in v]
    if isinstance(v, dict):
        return {k: denorm(x) for k, x in v.items()}
    return v


@pytest.fixture(scope="module")
def vectors(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("e2ap")
    example("write", str(out))
    return out


def test_pycrate_version():
    """The version these expectations were checked against (requirements.txt)."""
    from importlib.metadata import version

    assert version("pycrate") == "0.8.1"


def test_every_pdu_we_emit_decodes_in_pycrate_to_the_same_values(vectors: Path):
    expected = json.loads((vectors / "expected.json").read_text())
    kinds = set()
    for name, want in expected.items():
        ours = (vectors / f"{name}.aper").read_bytes()
        kinds.add((want[0], want[1]["procedureCode"]))
        if name in PYCRATE_DECODE_LIMITS:
            PDU.set_val(denorm(want))
            assert PDU.to_aper() == ours, f"{name}: pycrate encodes our values differently"
            continue
        PDU.from_aper(ours)
        assert norm(PDU.get_val()) == want, name
        assert PDU.to_aper() == ours, f"{name}: pycrate re-encode differs"
    # All eleven PDU types of the subset.
    assert len(kinds) == 11, kinds


def pycrate_pdus() -> dict[str, tuple]:
    """PDUs built in pycrate from values of its own (not from our vectors)."""
    rid = {"ricRequestorID": 65535, "ricInstanceID": 0}
    return {
        "py_setup_request": ("initiatingMessage", {"procedureCode": 1, "criticality": "reject", "value": ("E2setupRequest", {"protocolIEs": [
            {"id": 49, "criticality": "reject", "value": ("TransactionID", 200)},
            {"id": 3, "criticality": "reject", "value": ("GlobalE2node-ID", ("gNB", {
                "global-gNB-ID": {"plmn-id": b"\x13\xf0\x84", "gnb-id": ("gnb-ID", (0x3FFFFF, 22))},
                "gNB-DU-ID": 123456789}))},
            {"id": 10, "criticality": "reject", "value": ("RANfunctions-List", [
                {"id": 8, "criticality": "ignore", "value": ("RANfunction-Item", {
                    "ranFunctionID": 147, "ranFunctionDefinition": bytes(range(256)) * 2,
                    "ranFunctionRevision": 3, "ranFunctionOID": "1.3.6.1.4.1.53148.1.2.2.2"})}])},
            {"id": 50, "criticality": "reject", "value": ("E2nodeComponentConfigAddition-List", [
                {"id": 51, "criticality": "reject", "value": ("E2nodeComponentConfigAddition-Item", {
                    "e2nodeComponentInterfaceType": "ng",
                    "e2nodeComponentID": ("e2nodeComponentInterfaceTypeNG", {"amf-name": "amf.open5gs"}),
                    "e2nodeComponentConfiguration": {"e2nodeComponentRequestPart": b"\x00\x15",
                                                     "e2nodeComponentResponsePart": b"\x20"}})}])},
        ]})}),
        "py_setup_response": ("successfulOutcome", {"procedureCode": 1, "criticality": "reject", "value": ("E2setupResponse", {"protocolIEs": [
            {"id": 49, "criticality": "reject", "value": ("TransactionID", 0)},
            {"id": 4, "criticality": "reject", "value": ("GlobalRIC-ID", {"pLMN-Identity": b"\x00\xf1\x10", "ric-ID": (0xFFFFF, 20)})},
            {"id": 9, "criticality": "reject", "value": ("RANfunctionsID-List", [
                {"id": 6, "criticality": "ignore", "value": ("RANfunctionID-Item", {"ranFunctionID": 147, "ranFunctionRevision": 3})}])},
            {"id": 52, "criticality": "reject", "value": ("E2nodeComponentConfigAdditionAck-List", [
                {"id": 53, "criticality": "reject", "value": ("E2nodeComponentConfigAdditionAck-Item", {
                    "e2nodeComponentInterfaceType": "w1",
                    "e2nodeComponentID": ("e2nodeComponentInterfaceTypeW1", {"ng-eNB-DU-ID": 5}),
                    "e2nodeComponentConfigurationAck": {"updateOutcome": "success"}})}])},
        ]})}),
        "py_setup_failure": ("unsuccessfulOutcome", {"procedureCode": 1, "criticality": "reject", "value": ("E2setupFailure", {"protocolIEs": [
            {"id": 49, "criticality": "reject", "value": ("TransactionID", 17)},
            {"id": 1, "criticality": "ignore", "value": ("Cause", ("protocol", "semantic-error"))},
        ]})}),
        "py_subscription_request": ("initiatingMessage", {"procedureCode": 8, "criticality": "reject", "value": ("RICsubscriptionRequest", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
            {"id": 30, "criticality": "reject", "value": ("RICsubscriptionDetails", {
                "ricEventTriggerDefinition": b"\x00",
                "ricAction-ToBeSetup-List": [
                    {"id": 19, "criticality": "ignore", "value": ("RICaction-ToBeSetup-Item", {
                        "ricActionID": 0, "ricActionType": "report", "ricActionDefinition": b"\x00\x01"})},
                    {"id": 19, "criticality": "ignore", "value": ("RICaction-ToBeSetup-Item", {
                        "ricActionID": 255, "ricActionType": "insert",
                        "ricSubsequentAction": {"ricSubsequentActionType": "continue", "ricTimeToWait": "w1ms"}})},
                ]})},
        ]})}),
        "py_subscription_response": ("successfulOutcome", {"procedureCode": 8, "criticality": "reject", "value": ("RICsubscriptionResponse", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
            {"id": 17, "criticality": "reject", "value": ("RICaction-Admitted-List", [
                {"id": 14, "criticality": "ignore", "value": ("RICaction-Admitted-Item", {"ricActionID": 0})}])},
            {"id": 18, "criticality": "reject", "value": ("RICaction-NotAdmitted-List", [])},
        ]})}),
        "py_subscription_failure": ("unsuccessfulOutcome", {"procedureCode": 8, "criticality": "reject", "value": ("RICsubscriptionFailure", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 0)},
            {"id": 1, "criticality": "reject", "value": ("Cause", ("ricService", "ric-resource-limit"))},
        ]})}),
        "py_delete_request": ("initiatingMessage", {"procedureCode": 9, "criticality": "reject", "value": ("RICsubscriptionDeleteRequest", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
        ]})}),
        "py_delete_response": ("successfulOutcome", {"procedureCode": 9, "criticality": "reject", "value": ("RICsubscriptionDeleteResponse", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
        ]})}),
        "py_delete_failure": ("unsuccessfulOutcome", {"procedureCode": 9, "criticality": "reject", "value": ("RICsubscriptionDeleteFailure", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
            {"id": 1, "criticality": "ignore", "value": ("Cause", ("misc", "hardware-failure"))},
        ]})}),
        "py_indication": ("initiatingMessage", {"procedureCode": 5, "criticality": "ignore", "value": ("RICindication", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 5, "criticality": "reject", "value": ("RANfunctionID", 147)},
            {"id": 15, "criticality": "reject", "value": ("RICactionID", 0)},
            {"id": 27, "criticality": "reject", "value": ("RICindicationSN", 65535)},
            {"id": 28, "criticality": "reject", "value": ("RICindicationType", "report")},
            {"id": 25, "criticality": "reject", "value": ("RICindicationHeader", b"\xde\xad")},
            {"id": 26, "criticality": "reject", "value": ("RICindicationMessage", bytes(30000))},
        ]})}),
        "py_error_indication": ("initiatingMessage", {"procedureCode": 2, "criticality": "ignore", "value": ("ErrorIndication", {"protocolIEs": [
            {"id": 29, "criticality": "reject", "value": ("RICrequestID", rid)},
            {"id": 1, "criticality": "ignore", "value": ("Cause", ("ricRequest", "unspecified"))},
        ]})}),
    }


def test_pycrate_encoded_pdus_decode_in_ours_with_byte_identical_reencode(tmp_path: Path):
    files = {}
    for name, val in pycrate_pdus().items():
        PDU.set_val(val)
        path = tmp_path / f"{name}.aper"
        path.write_bytes(PDU.to_aper())
        files[str(path)] = (name, val)
    out = json.loads(example("decode", *files))
    assert len(out) == 11
    for path, res in out.items():
        name, val = files[path]
        assert res["ok"], f"{name}: {res.get('error')}"
        raw = Path(path).read_bytes()
        assert bytes.fromhex(res["reencoded"]) == raw, f"{name}: our re-encode differs"
        PDU.from_aper(raw)
        assert res["value"] == norm(PDU.get_val()), name


def test_garbage_is_refused_not_crashed(tmp_path: Path):
    bad = {"empty": b"", "garbage": b"\xff\x13\x37", "ric_control": bytes.fromhex("00040000")}
    paths = []
    for name, b in bad.items():
        p = tmp_path / f"{name}.aper"
        p.write_bytes(b)
        paths.append(str(p))
    out = json.loads(example("decode", *paths))
    assert all(not r["ok"] for r in out.values()), out
