"""E2SM-KPM v03.00: our codec (crates/isac-e2/src/kpm) against pycrate
compiling the ASN.1 modules, in both dialects:

* `standard`: E2SM-KPM v03.00 as O-RAN publishes it;
* `flexric`: FlexRIC's modified module (extension additions moved into the
  extension roots), the only one FlexRIC's KPM monitor decodes.

The modules are not in this repository: `.ci/run` downloads both files from
FlexRIC's public repository at a pinned commit, checks their SHA-256 and
puts them under target/kpm-asn/ (or $ISAC_KPM_ASN_DIR). Two directions:

1. Every value we emit (`e2_vectors kpm-write`) decodes in pycrate to the
   value we meant and pycrate re-encodes it byte-identically.
2. Values built here and encoded by pycrate decode in ours to the same
   values (`e2_vectors kpm-decode`), and our re-encode is byte-identical.
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import pytest

from test_e2ap_pycrate import REPO, example, norm

asnproc = pytest.importorskip("pycrate_asn1c.asnproc", reason="pycrate is in tests/python/requirements.txt")

ASN_DIR = Path(os.environ.get("ISAC_KPM_ASN_DIR", REPO / "target" / "kpm-asn"))
FILES = {"standard": "e2sm_kpm_v03.00_standard.asn1", "flexric": "e2sm_kpm_v03.00_modified.asn1"}


def compile_module(path: Path, out: Path):
    asnproc.GLOBAL.clear()
    asnproc.compile_text(path.read_text())
    asnproc.generate_modules(asnproc.PycrateGenerator, str(out))
    spec = importlib.util.spec_from_file_location(out.stem, out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # Leave pycrate's compiler state as found: the SM-SENS test compiles after.
    asnproc.GLOBAL.clear()
    return mod.E2SM_KPM_IEs


@pytest.fixture(scope="module")
def kpm(tmp_path_factory):
    missing = [f for f in FILES.values() if not (ASN_DIR / f).is_file()]
    if missing:
        unavailable = ASN_DIR / "UNAVAILABLE"
        if unavailable.is_file():
            pytest.skip(f"{missing} could not be fetched: {unavailable.read_text().strip()}")
        if os.environ.get("CI"):
            pytest.fail(f"{ASN_DIR}: {missing} missing (.ci/run downloads them)")
        pytest.skip(f"{ASN_DIR}: {missing} missing (.ci/run downloads them)")
    d = tmp_path_factory.mktemp("kpm")
    return {k: compile_module(ASN_DIR / f, d / f"kpm_{k}.py") for k, f in FILES.items()}


def asn_type(mod, name: str):
    return getattr(mod, name.replace("-", "_"))


@pytest.fixture(scope="module")
def vectors(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("kpm_vectors")
    example("kpm-write", str(out))
    return out


def test_pycrate_decodes_every_kpm_value_we_emit(kpm, vectors):
    expected = json.loads((vectors / "kpm_expected.json").read_text())
    types = {e["type"] for e in expected.values()}
    assert len(types) == 5, types
    assert {e["dialect"] for e in expected.values()} == set(FILES)
    for key, e in expected.items():
        t = asn_type(kpm[e["dialect"]], e["type"])
        ours = (vectors / f"{key}.aper").read_bytes()
        t.from_aper(ours)
        assert norm(t.get_val()) == e["value"], key
        assert t.to_aper() == ours, f"{key}: pycrate re-encodes differently"


def test_the_other_dialect_does_not_read_format4_or_format3(kpm, vectors):
    # The point of two dialects: FlexRIC's bytes are not the standard's.
    for key, other in [("kpm_action_f4_flexric_monitor.flexric", "standard"),
                       ("kpm_message_f3.standard", "flexric")]:
        e = json.loads((vectors / "kpm_expected.json").read_text())[key]
        t = asn_type(kpm[other], e["type"])
        try:
            t.from_aper((vectors / f"{key}.aper").read_bytes())
        except Exception:
            continue
        assert norm(t.get_val()) != e["value"], f"{key} reads the same in {other}"


def measurement(name):
    return {"measType": ("measName", name), "labelInfoList": [{"measLabel": {"noLabel": "true"}}]}


def independent_values():
    """Values of every type, not derived from our samples (reals with odd
    mantissas: DER's form, which is the one we write)."""
    f1 = {"measInfoList": [measurement("DRB.UEThpDl"), {"measType": ("measID", 7),
                                                         "labelInfoList": [{"measLabel": {"noLabel": "true"}}] * 3}],
          "granulPeriod": 100}
    guami = {"pLMNIdentity": bytes([0x13, 0xF0, 0x84]), "aMFRegionID": (0xAB, 8), "aMFSetID": (513, 10),
             "aMFPointer": (63, 6)}
    msg1 = {"measData": [{"measRecord": [("integer", 0), ("real", (-5, 2, 3)), ("noValue", 0)]},
                         {"measRecord": [("integer", 4294967295)], "incompleteFlag": "true"}],
            "measInfoList": [measurement("ISAC.DetPerCpi"), measurement("x")],
            "granulPeriod": 4294967295}
    return [
        ("E2SM-KPM-RANfunction-Description", {
            "ranFunction-Name": {"ranFunction-ShortName": "ORAN-E2SM-KPM", "ranFunction-E2SM-OID": "1.3.6.1.4.1.53148.1.3.2.2",
                                 "ranFunction-Description": "independent"},
            "ric-ReportStyle-List": [{"ric-ReportStyle-Type": 5, "ric-ReportStyle-Name": "five",
                                      "ric-ActionFormat-Type": 5, "measInfo-Action-List": [{"measName": "A"}, {"measName": "B"}],
                                      "ric-IndicationHeaderFormat-Type": 1, "ric-IndicationMessageFormat-Type": 3}],
        }),
        ("E2SM-KPM-EventTriggerDefinition", {"eventDefinition-formats": ("eventDefinition-Format1", {"reportingPeriod": 1})}),
        ("E2SM-KPM-ActionDefinition", {"ric-Style-Type": 1, "actionDefinition-formats": ("actionDefinition-Format1", f1)}),
        ("E2SM-KPM-ActionDefinition", {"ric-Style-Type": -3, "actionDefinition-formats": ("actionDefinition-Format4", {
            "matchingUeCondList": [
                {"testCondInfo": {"testType": ("sNSSAI", "true"), "testExpr": "equal", "testValue": ("valueInt", 1)}},
                {"testCondInfo": {"testType": ("rSRP", "true"), "testValue": ("valueReal", (3, 2, -7))}, "logicalOR": "true"},
                {"testCondInfo": {"testType": ("ul-rSRP", "true"), "testExpr": "lessthan"}},
                {"testCondInfo": {"testType": ("gBR", "true"), "testValue": ("valuePrtS", "abc")}},
            ],
            "subscriptionInfo": f1})}),
        ("E2SM-KPM-IndicationHeader", {"indicationHeader-formats": ("indicationHeader-Format1", {
            "colletStartTime": bytes(range(8)), "senderName": "n" * 400, "vendorName": "v"})}),
        ("E2SM-KPM-IndicationMessage", {"indicationMessage-formats": ("indicationMessage-Format1", msg1)}),
        ("E2SM-KPM-IndicationMessage", {"indicationMessage-formats": ("indicationMessage-Format3", {
            "ueMeasReportList": [{"ueID": ("gNB-UEID", {"amf-UE-NGAP-ID": 2**40 - 1, "guami": guami}), "measReport": msg1},
                                 {"ueID": ("gNB-UEID", {"amf-UE-NGAP-ID": 0, "guami": guami}),
                                  "measReport": {"measData": [{"measRecord": [("real", (1, 2, 0))]}]}}]})}),
    ]


def test_we_decode_what_pycrate_encodes(kpm, tmp_path):
    for dialect, mod in kpm.items():
        for i, (type_name, value) in enumerate(independent_values()):
            t = asn_type(mod, type_name)
            t.set_val(value)
            theirs = t.to_aper()
            f = tmp_path / f"{dialect}{i}.aper"
            f.write_bytes(theirs)
            got = json.loads(example("kpm-decode", type_name, dialect, str(f)))[str(f)]
            assert got["ok"], f"{dialect} {type_name} #{i}: {got.get('error')}"
            assert got["value"] == norm(value), f"{dialect} {type_name} #{i}"
            assert got["reencoded"] == theirs.hex(), f"{dialect} {type_name} #{i}: our re-encode differs"
