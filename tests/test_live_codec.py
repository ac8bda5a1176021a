"""Live plane codecs: O-RAN E2AP (pycrate's module, aligned PER), E2SM-SENS in both payload formats, framing."""

import math
import socket
import struct
from pathlib import Path

import pytest

asn1tools = pytest.importorskip("asn1tools", reason="the live extra (asn1tools) is not installed")

from hypothesis import given, settings, strategies as st  # noqa: E402

from isac_cli.live import e2ap, e2sm  # noqa: E402
from isac_cli.live.framing import MAX_FRAME, Closed, FrameError, frame, recv_frame, sctp_available  # noqa: E402
from isac_cli.phy import sm_sens  # noqa: E402
from isac_cli.phy.sm_sens import Detection, DetectionReport, ReportError, ReportLimits  # noqa: E402

pytest.importorskip("pycrate_asn1dir", reason="the live extra (pycrate) is not installed")

RID = e2ap.request_id(4242, 7)
CAUSE = e2ap.cause("ricRequest", "ran-function-id-invalid")
FUNC = {"ranFunctionID": e2sm.RAN_FUNCTION_ID, "ranFunctionDefinition": e2sm.ran_function_definition(2, 0.64, 64),
        "ranFunctionRevision": 1, "ranFunctionOID": e2sm.RAN_FUNCTION_OID}
ACTION = {"ricActionID": 1, "ricActionType": "report", "ricActionDefinition": e2sm.action_definition("asn1")}
ADDED = e2ap.component_config_addition()
ACKED = e2ap.component_config_ack(ADDED)

MESSAGES = [
    e2ap.E2Message("E2setupRequest", {"TransactionID": 3, "GlobalE2node-ID": e2ap.global_gnb_id(0xE2),
                                      "RANfunctionsAdded": [FUNC], "E2nodeComponentConfigAddition": ADDED}),
    e2ap.E2Message("E2setupResponse", {"TransactionID": 3, "GlobalRIC-ID": e2ap.global_ric_id(5),
                                       "RANfunctionsAccepted": [{"ranFunctionID": 200, "ranFunctionRevision": 1}],
                                       "E2nodeComponentConfigAdditionAck": ACKED}),
    e2ap.E2Message("E2setupResponse", {"TransactionID": 3, "GlobalRIC-ID": e2ap.global_ric_id(5),
                                       "RANfunctionsAccepted": [{"ranFunctionID": 200, "ranFunctionRevision": 1}],
                                       "RANfunctionsRejected": [{"ranFunctionID": 2, "cause": CAUSE}],
                                       "E2nodeComponentConfigAdditionAck": ACKED}),
    e2ap.E2Message("E2setupFailure", {"TransactionID": 3, "Cause": ("misc", "unspecified")}),
    e2ap.E2Message("RICsubscriptionRequest", {"RICrequestID": RID, "RANfunctionID": 200, "RICsubscriptionDetails": {
        "ricEventTriggerDefinition": e2sm.event_trigger(1), "ricAction-ToBeSetup-List": [ACTION]}}),
    e2ap.E2Message("RICsubscriptionResponse", {"RICrequestID": RID, "RANfunctionID": 200,
                                               "RICactions-Admitted": [{"ricActionID": 1}]}),
    e2ap.E2Message("RICsubscriptionResponse", {"RICrequestID": RID, "RANfunctionID": 200,
                                               "RICactions-Admitted": [{"ricActionID": 1}],
                                               "RICactions-NotAdmitted": [{"ricActionID": 2, "cause": CAUSE}]}),
    e2ap.E2Message("RICsubscriptionFailure", {"RICrequestID": RID, "RANfunctionID": 9, "Cause": CAUSE}),
    e2ap.E2Message("RICsubscriptionDeleteRequest", {"RICrequestID": RID, "RANfunctionID": 200}),
    e2ap.E2Message("RICsubscriptionDeleteResponse", {"RICrequestID": RID, "RANfunctionID": 200}),
    e2ap.E2Message("RICsubscriptionDeleteFailure", {"RICrequestID": RID, "RANfunctionID": 200,
                                                    "Cause": ("ricRequest", "request-id-unknown")}),
    e2ap.E2Message("RICindication", {"RICrequestID": RID, "RANfunctionID": 200, "RICactionID": 1, "RICindicationSN": 65535,
                                     "RICindicationType": "report", "RICindicationHeader": b"\x01" * 26,
                                     "RICindicationMessage": b"SR" + bytes(range(200))}),
]


def _raw_pdu():
    from pycrate_asn1dir import E2AP

    return E2AP.E2AP_PDU_Descriptions.E2AP_PDU


def _raw_encode(val) -> bytes:
    pdu = _raw_pdu()
    with e2ap.codec().lock:
        pdu.set_val(val)
        return pdu.to_aper()


def _raw_decode(data: bytes):
    pdu = _raw_pdu()
    with e2ap.codec().lock:
        pdu.from_aper(data)
        return pdu.get_val()


@pytest.fixture(scope="module")
def subset():
    """The former in-repo E2AP subset (asn1tools, open types as octets): an independent PER reader."""
    return asn1tools.compile_files(str(Path(__file__).parent / "data" / "e2ap_subset.asn"), "per")


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: m.name)
def test_e2ap_round_trip(msg):
    data = e2ap.encode(msg)
    assert e2ap.decode(data) == msg


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: m.name)
def test_e2ap_pdus_are_the_oran_modules_own(msg, subset):
    """Our PDUs decode with pycrate's O-RAN E2AP module itself and re-encode byte-identically;
    an independent aligned-PER implementation (asn1tools on the subset) reads the same procedure,
    criticality and IE ids and re-encodes the same bytes."""
    data = e2ap.encode(msg)
    outcome, pdu = _raw_decode(data)
    assert _raw_encode((outcome, pdu)) == data
    code, want_outcome = e2ap.codec().messages[msg.name]
    assert (outcome, pdu["procedureCode"], pdu["value"][0]) == (want_outcome, code, msg.name)
    ies = e2ap.codec().message_ies[msg.name]
    assert [f["id"] for f in pdu["value"][1]["protocolIEs"]] == [ies[n].id for n in ies if n in msg.ies]
    sub_outcome, sub_pdu = subset.decode("E2AP-PDU", data)
    assert subset.encode("E2AP-PDU", (sub_outcome, sub_pdu)) == data
    assert (sub_outcome, sub_pdu["procedureCode"], sub_pdu["criticality"]) == (outcome, code, pdu["criticality"])
    if msg.name != "E2setupRequest" and msg.name != "E2setupResponse":  # the subset lacks IEs 50 / 52
        body = subset.decode(msg.name, sub_pdu["value"])
        assert [(f["id"], f["criticality"]) for f in body["protocolIEs"]] == \
            [(f["id"], f["criticality"]) for f in pdu["value"][1]["protocolIEs"]]


def test_e2ap_procedure_codes_ie_ids_and_criticalities_are_e2aps():
    c = e2ap.codec()
    # O-RAN E2AP: E2setup 1, RICindication 5 (criticality ignore), RICsubscription 8, RICsubscriptionDelete 9
    assert {n: c.messages[n][0] for n in ("E2setupRequest", "RICindication", "RICsubscriptionRequest",
                                          "RICsubscriptionDeleteRequest")} == \
        {"E2setupRequest": 1, "RICindication": 5, "RICsubscriptionRequest": 8, "RICsubscriptionDeleteRequest": 9}
    assert c.procedures[5]["criticality"] == "ignore" and c.procedures[1]["criticality"] == "reject"
    ind = c.message_ies["RICindication"]
    assert [ind[n].id for n in ("RICrequestID", "RANfunctionID", "RICactionID", "RICindicationHeader",
                                "RICindicationMessage", "RICcallProcessID")] == [29, 5, 15, 25, 26, 20]
    setup, resp = c.message_ies["E2setupRequest"], c.message_ies["E2setupResponse"]
    assert (setup["E2nodeComponentConfigAddition"].id, setup["E2nodeComponentConfigAddition"].mandatory) == (50, True)
    assert (resp["E2nodeComponentConfigAdditionAck"].id, resp["E2nodeComponentConfigAdditionAck"].mandatory) == (52, True)
    assert c.message_ies["E2setupFailure"]["Cause"].criticality == "ignore"


def test_e2ap_indication_wire_prefix():
    # aligned PER: CHOICE index 0 (initiating, extensible: 1+2 bits), procedure code 5 in one
    # octet, criticality ignore (2 bits, aligned) -> 00 05 40
    data = e2ap.encode(MESSAGES[-1])
    assert data[:3] == b"\x00\x05\x40"


def _field(ie_id: int, crit: str, value) -> dict:
    return {"id": ie_id, "criticality": crit, "value": value}


INDICATION_FIELDS = [
    _field(29, "reject", ("RICrequestID", RID)), _field(5, "reject", ("RANfunctionID", 200)),
    _field(15, "reject", ("RICactionID", 1)), _field(28, "reject", ("RICindicationType", "report")),
    _field(25, "reject", ("RICindicationHeader", b"h")), _field(26, "reject", ("RICindicationMessage", b"m")),
]


def _indication(fields) -> bytes:
    return _raw_encode(("initiatingMessage", {"procedureCode": 5, "criticality": "ignore",
                                              "value": ("RICindication", {"protocolIEs": fields})}))


def test_e2ap_accepts_the_optional_ies_it_does_not_use():
    """Messages built by the O-RAN module with IEs and fields this plane never sends decode
    whole: nothing dropped."""
    ind = e2ap.decode(_indication(INDICATION_FIELDS + [_field(20, "reject", ("RICcallProcessID", b"cp-7"))]))
    assert ind.get("RICcallProcessID") == b"cp-7" and ind.get("RICindicationMessage") == b"m"
    node = ("gNB", {"global-gNB-ID": {"plmn-id": e2ap.PLMN, "gnb-id": ("gnb-ID", (0xE2, 24))}, "gNB-DU-ID": 17})
    setup = _raw_encode(("initiatingMessage", {"procedureCode": 1, "criticality": "reject", "value": (
        "E2setupRequest", {"protocolIEs": [
            _field(49, "reject", ("TransactionID", 4)), _field(3, "reject", ("GlobalE2node-ID", node)),
            _field(10, "reject", ("RANfunctions-List", [_field(8, "ignore", ("RANfunction-Item", FUNC))])),
            _field(50, "reject", ("E2nodeComponentConfigAddition-List", [
                _field(51, "reject", ("E2nodeComponentConfigAddition-Item", ADDED[0]))]))]})}))
    msg = e2ap.decode(setup)
    assert msg.get("GlobalE2node-ID")[1]["gNB-DU-ID"] == 17
    assert msg.get("E2nodeComponentConfigAddition") == ADDED and msg.get("RANfunctionsAdded") == [FUNC]
    later = {**ACTION, "ricSubsequentAction": {"ricSubsequentActionType": "continue", "ricTimeToWait": "w10ms"}}
    sub = e2ap.E2Message("RICsubscriptionRequest", {"RICrequestID": RID, "RANfunctionID": 200, "RICsubscriptionDetails": {
        "ricEventTriggerDefinition": e2sm.event_trigger(1), "ricAction-ToBeSetup-List": [later]}})
    assert e2ap.decode(e2ap.encode(sub)).get("RICsubscriptionDetails")["ricAction-ToBeSetup-List"] == [later]


@pytest.mark.parametrize("crit", ["reject", "ignore", "notify"])
def test_e2ap_unknown_ie_follows_its_criticality(crit):
    """E2AP §10.3.5: an IE the message does not define is rejected, ignored, or ignored and
    reported, by the criticality the sender gave it."""
    data = _indication(INDICATION_FIELDS + [_field(200, crit, ("_unk_004", b"\x01\x02"))])
    if crit == "reject":
        with pytest.raises(e2ap.E2apError, match="unknown IE id 200 with criticality reject"):
            e2ap.decode(data)
        return
    msg = e2ap.decode(data)
    assert msg.get("RICindicationMessage") == b"m" and 200 not in msg.ies
    assert msg.notify == ((200,) if crit == "notify" else ())
    if crit == "notify":  # the report it earns: an ERROR INDICATION naming IE 200 as not understood
        err = e2ap.decode(e2ap.encode(e2ap.error_indication(msg)))
        diag = err.get("CriticalityDiagnostics")
        assert err.name == "ErrorIndication" and err.request_id == (4242, 7)
        assert (diag["procedureCode"], diag["triggeringMessage"]) == (5, "initiating-message")
        assert diag["iEsCriticalityDiagnostics"] == [{"iECriticality": "notify", "iE-ID": 200,
                                                      "typeOfError": "not-understood"}]


@pytest.mark.parametrize("bad", [b"", b"\x00", b"\xff\xff\xff", b"\x00\x07\x00\x00", b"\x00\x05\x40\x7f\x00"])
def test_e2ap_malformed_is_one_line_error(bad):
    with pytest.raises(e2ap.E2apError) as ei:
        e2ap.decode(bad)
    assert "\n" not in str(ei.value)


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: m.name)
def test_e2ap_every_truncation_and_trailing_byte_rejected(msg):
    data = e2ap.encode(msg)
    for n in range(len(data)):
        with pytest.raises(e2ap.E2apError):
            e2ap.decode(data[:n])
    with pytest.raises(e2ap.E2apError, match="1 byte"):
        e2ap.decode(data + b"\x00")


def test_e2ap_missing_mandatory_ie():
    with pytest.raises(e2ap.E2apError, match="mandatory IE RANfunctionID .id 5. missing"):
        e2ap.encode(e2ap.E2Message("RICsubscriptionDeleteRequest", {"RICrequestID": RID}))
    with pytest.raises(e2ap.E2apError, match="mandatory IE E2nodeComponentConfigAddition .id 50. missing"):
        e2ap.encode(e2ap.E2Message("E2setupRequest", {"TransactionID": 3, "GlobalE2node-ID": e2ap.global_gnb_id(1),
                                                      "RANfunctionsAdded": [FUNC]}))
    # a PDU whose message lacks it, built with the O-RAN module itself
    pdu = _raw_encode(("initiatingMessage", {"procedureCode": 9, "criticality": "reject", "value": (
        "RICsubscriptionDeleteRequest", {"protocolIEs": [_field(29, "reject", ("RICrequestID", RID))]})}))
    with pytest.raises(e2ap.E2apError, match="mandatory IE RANfunctionID .id 5. missing"):
        e2ap.decode(pdu)


def test_e2ap_constraint_violation_on_encode():
    with pytest.raises(e2ap.E2apError, match="RICsubscriptionDeleteRequest"):
        e2ap.encode(e2ap.E2Message("RICsubscriptionDeleteRequest", {"RICrequestID": RID, "RANfunctionID": 5000}))
    with pytest.raises(e2ap.E2apError, match="no component 'colour'"):
        e2ap.encode(e2ap.E2Message("RICsubscriptionDeleteRequest", {"RICrequestID": {**RID, "colour": 1},
                                                                    "RANfunctionID": 5}))


# --- E2SM-SENS ------------------------------------------------------------------------------

LIM = ReportLimits(85.0, 4.515 * (1 + 1e-6))
REPORT = DetectionReport(2_235_000, 3, (Detection(27.3, -1.2, 10.5, math.nan, 22.0, 5.0, 22, 60),
                                        Detection(30.1, 0.5, -3.0, 2.0, 12.0, 1.0, 25, 70)))


def _same(a: DetectionReport, b: DetectionReport) -> bool:
    """Same pair, limits and detections (floats compared as numbers: NaN equals NaN, and the
    ASN.1 REAL of asn1tools writes -0.0 as 0.0)."""
    def eq(x, y):
        return x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))

    return (a.pair, a.limits, len(a)) == (b.pair, b.limits, len(b)) and all(
        eq(getattr(d, f), getattr(e, f)) for d, e in zip(a.detections, b.detections) for f in Detection.__annotations__)


@pytest.mark.parametrize("fmt", e2sm.FORMATS)
def test_sm_sens_formats_round_trip_and_agree(fmt):
    data = e2sm.encode_report(REPORT, LIM, fmt)
    got = e2sm.decode_report(data, fmt)
    plain = sm_sens.decode(sm_sens.encode(REPORT, LIM))
    assert got.pair == 3 and len(got) == 2 and math.isnan(got.detections[0].elevation_deg)
    assert _same(got, plain)  # both formats carry the same float32 values, pair id and limits


@pytest.mark.parametrize("fmt", e2sm.FORMATS)
def test_sm_sens_formats_detect_corruption(fmt):
    data = bytearray(e2sm.encode_report(REPORT, LIM, fmt))
    # flip one bit inside the report body: CRC (plain trailer / ASN.1 crc32 field) catches it
    data[len(data) // 2] ^= 0x10
    with pytest.raises(ReportError):
        e2sm.decode_report(bytes(data), fmt)
    for n in range(len(data)):
        with pytest.raises(ReportError):
            e2sm.decode_report(bytes(e2sm.encode_report(REPORT, LIM, fmt))[:n], fmt)


def test_asn1_report_rejects_out_of_limit_field_with_valid_crc():
    import zlib

    body = e2sm.spec().encode("SENS-Report", {
        "schemaVersion": 2, "pair": 0, "timestamp-us": 1, "limits": {"rangeMax-m": 85.0, "rangeRateMax-mps": 4.5},
        "detections": [{"excessRange-m": 99.0, "rangeRate-mps": 0.0, "azimuth-deg": 0.0, "snr-dB": 1.0,
                        "cfarMargin-dB": 1.0, "rangeBin": 1, "dopplerBin": 1}]})
    msg = e2sm.spec().encode("E2SM-SENS-IndicationMessage", {"report": body, "crc32": zlib.crc32(body)})
    with pytest.raises(ReportError, match="excess_range_m"):
        e2sm.decode_report(msg, "asn1")


@pytest.mark.parametrize("fmt", e2sm.FORMATS)
def test_indication_header_round_trip(fmt):
    h = e2sm.IndicationHeader(63, 40.635, 2**63 + 12345, 31.25, 2, True)
    assert e2sm.decode_header(e2sm.encode_header(h, fmt), fmt) == h
    with pytest.raises(ReportError):
        e2sm.decode_header(e2sm.encode_header(h, fmt)[:-1], fmt)


def test_subscription_definitions_round_trip():
    assert e2sm.decode_event_trigger(e2sm.event_trigger(1)) == 1
    for fmt in e2sm.FORMATS:
        assert e2sm.decode_action_definition(e2sm.action_definition(fmt)) == fmt
    d = e2sm.decode_ran_function_definition(e2sm.ran_function_definition(2, 0.64, 64))
    assert (d["numPairs"], d["cpiPeriod-us"], d["numCPI"]) == (2, 640000, 64)
    with pytest.raises(ReportError, match="payload format"):
        e2sm.action_definition("json")


_f32 = st.floats(width=32, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 85, width=32), st.floats(-4.5, 4.5, width=32), st.floats(-90, 90, width=32),
                          st.one_of(st.just(math.nan), st.floats(-90, 90, width=32)), st.floats(-50, 200, width=32),
                          st.floats(-50, 200, width=32), st.integers(0, 65535), st.integers(0, 65535)), max_size=16),
       st.integers(0, 255), st.integers(0, 2**64 - 1))
def test_formats_agree_on_any_report(rows, pair, ts):
    rep = DetectionReport(ts, pair, tuple(Detection(*r) for r in rows))
    a = e2sm.decode_report(e2sm.encode_report(rep, LIM, "plain"), "plain")
    b = e2sm.decode_report(e2sm.encode_report(rep, LIM, "asn1"), "asn1")
    assert _same(a, b) and a.cpi_timestamp_us == b.cpi_timestamp_us == ts


# --- framing --------------------------------------------------------------------------------

def test_frames_on_a_socket():
    a, b = socket.socketpair()
    with a, b:
        a.sendall(frame(b"one") + frame(b"\x00" * 70000))
        assert recv_frame(b) == b"one"
        assert recv_frame(b) == b"\x00" * 70000
        a.sendall(struct.pack(">I", MAX_FRAME + 1))
        with pytest.raises(FrameError, match="outside"):
            recv_frame(b)
    a, b = socket.socketpair()
    with b:
        a.sendall(struct.pack(">I", 10) + b"abc")
        a.close()
        with pytest.raises(FrameError, match="truncated frame: 3 of 10"):
            recv_frame(b)
    a, b = socket.socketpair()
    with b:
        a.close()
        with pytest.raises(Closed):
            recv_frame(b)


def test_sctp_probe_is_consistent():
    ok, why = sctp_available()
    assert ok or why  # a reason whenever there is no SCTP
    if not ok:
        with pytest.raises(OSError):
            socket.socket(socket.AF_INET, socket.SOCK_STREAM, getattr(socket, "IPPROTO_SCTP", 132))
