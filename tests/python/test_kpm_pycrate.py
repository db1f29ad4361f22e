"""E2SM-KPM v03.00: our codec (crates/isac-e2/src/kpm) against pycrate
compiling the ASN.1 modules, in both dialects:

* `standard`: E2SM-KPM v03.00 as O-RAN publishes it;
* `flexric`: FlexRIC's modified module (extension additions moved into the
  extension roots), the only one FlexRIC's KPM monitor decodes.

The standard module is crates/isac-e2/asn1/e2sm-kpm-v03.00.asn (every type
the KPM PDUs reach, retyped); FlexRIC's dialect is derived from it here by
moving the extension marker behind the additions in the types FlexRIC's
module changes (`FLEXRIC_MOVES`). Two directions:

1. Every value we emit (`e2_vectors kpm-write`) decodes in pycrate to the
   value we meant and pycrate re-encodes it byte-identically.
2. Values built here and encoded by pycrate decode in ours to the same
   values (`e2_vectors kpm-decode`), and our re-encode is byte-identical.

Where the full modules are at hand (`.ci/run` tries to download both from
FlexRIC's public repository at a pinned commit, SHA-256 checked, into
target/kpm-asn/ or $ISAC_KPM_ASN_DIR), the in-tree module and its derived
dialect are also checked to read every vector exactly as the full ones do.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
from pathlib import Path

import pytest

from test_e2ap_pycrate import REPO, example, norm

asnproc = pytest.importorskip("pycrate_asn1c.asnproc", reason="pycrate is in tests/python/requirements.txt")

IN_TREE = REPO / "crates" / "isac-e2" / "asn1" / "e2sm-kpm-v03.00.asn"
ASN_DIR = Path(os.environ.get("ISAC_KPM_ASN_DIR", REPO / "target" / "kpm-asn"))
FILES = {"standard": "e2sm_kpm_v03.00_standard.asn1", "flexric": "e2sm_kpm_v03.00_modified.asn1"}

# The types whose extension additions FlexRIC's module moves into the root
# (its ie/README.md: its asn1c did not generate extension additions).
FLEXRIC_MOVES = (
    "TestCond-Type",
    "TestCond-Value",
    "MeasurementCondItem",
    "MeasurementCondUEidItem",
    "E2SM-KPM-ActionDefinition",
    "E2SM-KPM-ActionDefinition-Format1",
    "E2SM-KPM-IndicationMessage",
)


def flexric_dialect(text: str) -> str:
    """The standard module with FlexRIC's edit: in each type of
    `FLEXRIC_MOVES`, the first `...,` marker (the only one with additions
    behind it) moves behind the additions, which join the root."""
    for name in FLEXRIC_MOVES:
        start = text.index(f"\n{name} ::=")
        end_of_type = text.index("\n\n", start + 1)
        m = re.compile(r"\n( *)\.\.\.,\n").search(text, start, end_of_type)
        assert m, f"{name}: no extension additions in the in-tree module"
        close = re.compile(r"\n *\}").search(text, m.end(), end_of_type)
        assert close, f"{name}: additions not closed"
        additions = text[m.end():close.start()].rstrip()
        text = text[:m.start()] + "\n" + additions + ",\n" + m.group(1) + "..." + text[close.start():]
    return text


def compile_text(text: str, out: Path):
    asnproc.GLOBAL.clear()
    asnproc.compile_text(text)
    asnproc.generate_modules(asnproc.PycrateGenerator, str(out))
    spec = importlib.util.spec_from_file_location(out.stem, out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # Leave pycrate's compiler state as found: the SM-SENS test compiles after.
    asnproc.GLOBAL.clear()
    return mod.E2SM_KPM_IEs


@pytest.fixture(scope="module")
def kpm(tmp_path_factory):
    d = tmp_path_factory.mktemp("kpm")
    text = IN_TREE.read_text()
    return {"standard": compile_text(text, d / "kpm_standard.py"),
            "flexric": compile_text(flexric_dialect(text), d / "kpm_flexric.py")}


@pytest.fixture(scope="module")
def kpm_full(tmp_path_factory):
    missing = [f for f in FILES.values() if not (ASN_DIR / f).is_file()]
    if missing:
        unavailable = ASN_DIR / "UNAVAILABLE"
        why = unavailable.read_text().strip() if unavailable.is_file() else ".ci/run downloads them"
        pytest.skip(f"{ASN_DIR}: {missing} missing ({why}); the in-tree module is checked without them")
    d = tmp_path_factory.mktemp("kpm_full")
    return {k: compile_text((ASN_DIR / f).read_text(), d / f"kpm_full_{k}.py") for k, f in FILES.items()}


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


def test_flexric_dialect_moves_only_the_markers():
    std = IN_TREE.read_text()
    fx = flexric_dialect(std)
    assert fx != std
    # Same lines but for the moved markers and the commas they take along.
    strip = lambda t: sorted(l.strip().rstrip(",") for l in t.splitlines() if l.strip())
    assert strip(fx) == strip(std)
    assert fx.count("...,\n") == std.count("...,\n") - len(FLEXRIC_MOVES)


def test_in_tree_module_reads_every_vector_as_the_full_modules(kpm, kpm_full, vectors, tmp_path):
    expected = json.loads((vectors / "kpm_expected.json").read_text())
    cases = [(e["dialect"], e["type"], (vectors / f"{key}.aper").read_bytes()) for key, e in expected.items()]
    for dialect, mod in kpm_full.items():
        for type_name, value in independent_values():
            t = asn_type(mod, type_name)
            t.set_val(value)
            cases.append((dialect, type_name, t.to_aper()))
    for dialect, type_name, b in cases:
        full, ours = asn_type(kpm_full[dialect], type_name), asn_type(kpm[dialect], type_name)
        full.from_aper(b)
        ours.from_aper(b)
        assert norm(ours.get_val()) == norm(full.get_val()), f"{dialect} {type_name}"
        assert ours.to_aper() == full.to_aper() == b, f"{dialect} {type_name}"
