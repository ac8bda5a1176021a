"""E2AP subset (aligned PER, asn1tools) from the ASN.1 module ``e2ap.asn`` beside this file.

The module types every open value as ``OpenType`` (an OCTET STRING holding the value's own
aligned-PER encoding, which is how X.691 encodes an open type); the tables below are the
information object sets of O-RAN E2AP the module cannot express: for each procedure code the
message each outcome carries and its criticality, for each message the IEs (id, criticality,
type, presence), and for each list IE the item IE wrapped in its single containers.

A message is :class:`E2Message` ``(name, ies)``: ``name`` is the ASN.1 message type
(``"RICindication"``), ``ies`` maps an IE name (``"RICrequestID"``) to its value as asn1tools
represents it (a dict for a SEQUENCE, a ``(name, value)`` tuple for a CHOICE, a list of item
dicts for a list IE). :func:`encode` and :func:`decode` are inverse; every malformed input
raises :class:`E2apError` (one line), never another exception.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

ASN_FILE = Path(__file__).with_name("e2ap.asn")


class E2apError(ValueError):
    """Bytes that are not a valid E2AP PDU of this subset, or a message that cannot be encoded."""


# procedure code -> (procedure name, criticality, {outcome: message type})
PROCEDURES: dict[int, tuple[str, str, dict[str, str]]] = {
    1: ("E2setup", "reject", {"initiatingMessage": "E2setupRequest", "successfulOutcome": "E2setupResponse",
                              "unsuccessfulOutcome": "E2setupFailure"}),
    5: ("RICindication", "ignore", {"initiatingMessage": "RICindication"}),
    8: ("RICsubscription", "reject", {"initiatingMessage": "RICsubscriptionRequest",
                                      "successfulOutcome": "RICsubscriptionResponse",
                                      "unsuccessfulOutcome": "RICsubscriptionFailure"}),
    9: ("RICsubscriptionDelete", "reject", {"initiatingMessage": "RICsubscriptionDeleteRequest",
                                            "successfulOutcome": "RICsubscriptionDeleteResponse",
                                            "unsuccessfulOutcome": "RICsubscriptionDeleteFailure"}),
}
MESSAGES: dict[str, tuple[int, str]] = {msg: (code, outcome) for code, (_, _, outs) in PROCEDURES.items()
                                        for outcome, msg in outs.items()}


@dataclass(frozen=True)
class IE:
    id: int
    criticality: str
    type: str
    mandatory: bool = True
    item: tuple[int, str, str] | None = None  # list IE: (item IE id, item criticality, item type)


# IE name -> definition (E2AP-IEs ids; criticalities as E2AP's object sets give them)
_IES = {
    "Cause": IE(1, "ignore", "Cause"),
    "GlobalE2node-ID": IE(3, "reject", "GlobalE2node-ID"),
    "GlobalRIC-ID": IE(4, "reject", "GlobalRIC-ID"),
    "RANfunctionID": IE(5, "reject", "RANfunctionID"),
    "RANfunctionsAccepted": IE(9, "reject", "RANfunctionsID-List", item=(6, "ignore", "RANfunctionID-Item")),
    "RANfunctionsAdded": IE(10, "reject", "RANfunctions-List", item=(8, "ignore", "RANfunction-Item")),
    "RANfunctionsRejected": IE(13, "reject", "RANfunctionsIDcause-List", False,
                               item=(7, "ignore", "RANfunctionIDcause-Item")),
    "RICactionID": IE(15, "reject", "RICactionID"),
    "RICactions-Admitted": IE(17, "reject", "RICaction-Admitted-List", item=(14, "ignore", "RICaction-Admitted-Item")),
    "RICactions-NotAdmitted": IE(18, "reject", "RICaction-NotAdmitted-List", False,
                                 item=(16, "ignore", "RICaction-NotAdmitted-Item")),
    "RICindicationHeader": IE(25, "reject", "RICindicationHeader"),
    "RICindicationMessage": IE(26, "reject", "RICindicationMessage"),
    "RICindicationSN": IE(27, "reject", "RICindicationSN", False),
    "RICindicationType": IE(28, "reject", "RICindicationType"),
    "RICrequestID": IE(29, "reject", "RICrequestID"),
    "RICsubscriptionDetails": IE(30, "reject", "RICsubscriptionDetails"),
    "TransactionID": IE(49, "reject", "TransactionID"),
}


# item lists nested inside an IE's value: type -> {field: (item IE id, criticality, item type)}
NESTED_LISTS: dict[str, dict[str, tuple[int, str, str]]] = {
    "RICsubscriptionDetails": {"ricAction-ToBeSetup-List": (19, "ignore", "RICaction-ToBeSetup-Item")},
}


def _ies(*names: str, optional: tuple[str, ...] = ()) -> dict[str, IE]:
    """The IEs ``names`` in this (wire) order; those in ``optional`` may be absent."""
    out = {}
    for n in names:
        ie = _IES[n]
        out[n] = IE(ie.id, ie.criticality, ie.type, n not in optional, ie.item)
    return out


# message type -> its IEs in encoding order (E2AP-PDU-Contents)
MESSAGE_IES: dict[str, dict[str, IE]] = {
    "E2setupRequest": _ies("TransactionID", "GlobalE2node-ID", "RANfunctionsAdded"),
    "E2setupResponse": _ies("TransactionID", "GlobalRIC-ID", "RANfunctionsAccepted", "RANfunctionsRejected",
                            optional=("RANfunctionsRejected",)),
    "E2setupFailure": _ies("TransactionID", "Cause"),
    "RICsubscriptionRequest": _ies("RICrequestID", "RANfunctionID", "RICsubscriptionDetails"),
    "RICsubscriptionResponse": _ies("RICrequestID", "RANfunctionID", "RICactions-Admitted", "RICactions-NotAdmitted",
                                    optional=("RICactions-NotAdmitted",)),
    "RICsubscriptionFailure": _ies("RICrequestID", "RANfunctionID", "Cause"),
    "RICsubscriptionDeleteRequest": _ies("RICrequestID", "RANfunctionID"),
    "RICsubscriptionDeleteResponse": _ies("RICrequestID", "RANfunctionID"),
    "RICsubscriptionDeleteFailure": _ies("RICrequestID", "RANfunctionID", "Cause"),
    "RICindication": _ies("RICrequestID", "RANfunctionID", "RICactionID", "RICindicationSN", "RICindicationType",
                          "RICindicationHeader", "RICindicationMessage", optional=("RICindicationSN",)),
}


@dataclass(frozen=True)
class E2Message:
    name: str
    ies: dict = field(default_factory=dict)

    @property
    def procedure(self) -> str:
        return PROCEDURES[MESSAGES[self.name][0]][0]

    def get(self, ie: str, default=None):
        return self.ies.get(ie, default)

    @property
    def request_id(self) -> tuple[int, int] | None:
        r = self.ies.get("RICrequestID")
        return None if r is None else (int(r["ricRequestorID"]), int(r["ricInstanceID"]))


@lru_cache(maxsize=1)
def spec():
    """The compiled E2AP subset (aligned PER)."""
    import asn1tools

    return asn1tools.compile_files(str(ASN_FILE), "per")


def _wrap_items(item: tuple[int, str, str], items, what: str) -> list[dict]:
    item_id, item_crit, item_type = item
    if not isinstance(items, (list, tuple)):
        raise E2apError(f"{what}: expected a list of items, got {type(items).__name__}")
    return [{"id": item_id, "criticality": item_crit, "value": _enc(item_type, it, f"{what} item")} for it in items]


def _unwrap_items(item: tuple[int, str, str], fields, what: str) -> list:
    item_id, _, item_type = item
    out = []
    for it in fields:
        if it["id"] != item_id:
            raise E2apError(f"{what}: item IE id {it['id']}, expected {item_id}")
        out.append(_dec(item_type, it["value"], f"{what} item"))
    return out


def _enc_value(ie: IE, v, what: str) -> bytes:
    if ie.item is not None:
        v = _wrap_items(ie.item, v, what)
    elif ie.type in NESTED_LISTS and isinstance(v, dict):
        v = dict(v)
        for fld, item in NESTED_LISTS[ie.type].items():
            if fld in v:
                v[fld] = _wrap_items(item, v[fld], f"{what}.{fld}")
    return _enc(ie.type, v, what)


def _dec_value(ie: IE, data: bytes, what: str):
    v = _dec(ie.type, data, what)
    if ie.item is not None:
        return _unwrap_items(ie.item, v, what)
    for fld, item in NESTED_LISTS.get(ie.type, {}).items():
        v[fld] = _unwrap_items(item, v[fld], f"{what}.{fld}")
    return v


def _enc(type_name: str, value, what: str) -> bytes:
    try:
        return spec().encode(type_name, value, check_constraints=True)
    except Exception as exc:  # asn1tools raises EncodeError / ConstraintsError / others on bad input
        raise E2apError(f"cannot encode {what} as {type_name}: {_one_line(exc)}") from None


def _dec(type_name: str, data: bytes, what: str):
    try:
        return spec().decode(type_name, data, check_constraints=True)
    except Exception as exc:  # DecodeError, ConstraintsError, IndexError on truncated input, ...
        raise E2apError(f"{what}: not a valid {type_name} ({_one_line(exc)})") from None


def _one_line(exc: Exception) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:200]


def encode(msg: E2Message) -> bytes:
    """The E2AP-PDU of ``msg`` (aligned PER)."""
    if msg.name not in MESSAGE_IES:
        raise E2apError(f"unknown E2AP message {msg.name!r} (this subset: {', '.join(MESSAGE_IES)})")
    table = MESSAGE_IES[msg.name]
    unknown = set(msg.ies) - set(table)
    if unknown:
        raise E2apError(f"{msg.name}: no IE {sorted(unknown)[0]!r} in this message")
    fields = []
    for name, ie in table.items():
        if name not in msg.ies:
            if ie.mandatory:
                raise E2apError(f"{msg.name}: mandatory IE {name} missing")
            continue
        value = _enc_value(ie, msg.ies[name], f"{msg.name}.{name}")
        fields.append({"id": ie.id, "criticality": ie.criticality, "value": value})
    body = _enc(msg.name, {"protocolIEs": fields}, msg.name)
    code, outcome = MESSAGES[msg.name]
    return _enc("E2AP-PDU", (outcome, {"procedureCode": code, "criticality": PROCEDURES[code][1], "value": body}),
                "E2AP-PDU")


def decode(data: bytes) -> E2Message:
    """Parse an E2AP-PDU of this subset; :class:`E2apError` on anything else."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise E2apError(f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if not data:
        raise E2apError("empty E2AP PDU")
    outcome, pdu = _dec("E2AP-PDU", data, "E2AP-PDU")
    code = pdu["procedureCode"]
    if code not in PROCEDURES:
        raise E2apError(f"procedure code {code} is not in this E2AP subset ({sorted(PROCEDURES)})")
    name = PROCEDURES[code][2].get(outcome)
    if name is None:
        raise E2apError(f"procedure {PROCEDURES[code][0]} has no {outcome}")
    table = MESSAGE_IES[name]
    by_id = {ie.id: (n, ie) for n, ie in table.items()}
    ies = {}
    for f in _dec(name, pdu["value"], name)["protocolIEs"]:
        if f["id"] not in by_id:
            if f["criticality"] == "reject":
                raise E2apError(f"{name}: unknown IE id {f['id']} with criticality reject")
            continue  # ignore / notify: skipped, as E2AP's rules for an unknown IE say
        n, ie = by_id[f["id"]]
        if n in ies:
            raise E2apError(f"{name}: IE {n} (id {ie.id}) twice")
        ies[n] = _dec_value(ie, f["value"], f"{name}.{n}")
    for n, ie in table.items():
        if ie.mandatory and n not in ies:
            raise E2apError(f"{name}: mandatory IE {n} missing")
    return E2Message(name, ies)


# --- builders for the messages the sensing plane exchanges ----------------------------------

PLMN = b"\x00\xf1\x10"  # MCC 001, MNC 01 (test network)


def request_id(requestor: int, instance: int) -> dict:
    return {"ricRequestorID": int(requestor), "ricInstanceID": int(instance)}


def global_gnb_id(gnb_id: int) -> tuple:
    """A 24-bit gNB identifier in the test PLMN."""
    return ("gNB", {"global-gNB-ID": {"plmn-id": PLMN, "gnb-id": ("gnb-ID", (int(gnb_id).to_bytes(3, "big"), 24))}})


def global_ric_id(ric_id: int = 1) -> dict:
    return {"pLMN-Identity": PLMN, "ric-ID": ((int(ric_id) << 4).to_bytes(3, "big"), 20)}


def cause(group: str, value: str) -> tuple:
    return (group, value)
