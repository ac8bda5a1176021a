"""O-RAN E2AP (aligned PER) through the O-RAN module that pycrate compiles (``pycrate_asn1dir.E2AP``).

Version: the E2AP ASN.1 that pycrate 0.8.1 ships, module OIDs under
``{1 3 6 1 4 1 53148 1 2 1}`` (oran(53148) e2(1) version2(2) e2ap(1)); its elementary procedures
include RIC QUERY (16) and RIC SUBSCRIPTION AUDIT (17), so it is the E2AP of O-RAN.WG3.E2AP v03
or later. The codec's own information object classes type every open value: this module only
names the IEs and flattens the single containers, everything else is the codec's.

A message is :class:`E2Message` ``(name, ies)``: ``name`` is the ASN.1 message type
(``"RICindication"``), ``ies`` maps an IE name, the E2AP constant ``id-<name>`` without its
prefix (``"RICrequestID"``), to its value as pycrate represents it: a dict for a SEQUENCE, a
``(name, value)`` tuple for a CHOICE, ``(uint, num_bits)`` for a BIT STRING, and, for a list of
single containers (``RANfunctions-List``, ``ricAction-ToBeSetup-List``, ...), the list of its item
values. :func:`encode` and :func:`decode` are inverse; every malformed input raises
:class:`E2apError` (one line), never another exception.

Unknown IEs follow E2AP's abstract-syntax rules (O-RAN.WG3.E2AP §10.3.4.2 / §10.3.5): an IE whose
id the message (or list) does not define is, by the criticality the sender gave it, ``reject``:
the whole message refused; ``ignore``: skipped; ``notify``: skipped and its id kept in
:attr:`E2Message.notify` (the receiver may answer with an ERROR INDICATION). IEs the message
defines but this project does not use (``RICcallProcessID``, ``TimeToWait``, ``gNB-DU-ID``,
``ricSubsequentAction``, ...) are decoded and kept.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

E2AP_RELEASE = "O-RAN E2AP (module OID 1.3.6.1.4.1.53148.1.2.1, as compiled in pycrate 0.8.1)"
OUTCOMES = {"InitiatingMessage": "initiatingMessage", "SuccessfulOutcome": "successfulOutcome",
            "UnsuccessfulOutcome": "unsuccessfulOutcome"}


class E2apError(ValueError):
    """Bytes that are not a valid E2AP PDU, or a message that cannot be encoded."""


@dataclass(frozen=True)
class IE:
    """One IE of a message's protocol-IE set (E2AP-PDU-Contents)."""
    id: int
    name: str
    criticality: str  # reject / ignore / notify
    presence: str  # mandatory / optional / conditional
    type: object = field(repr=False, compare=False)  # the codec's type object

    @property
    def mandatory(self) -> bool:
        return self.presence == "mandatory"

    @property
    def type_name(self) -> str:
        return _type_name(self.type)


@dataclass(frozen=True)
class E2Message:
    name: str
    ies: dict = field(default_factory=dict)
    notify: tuple[int, ...] = ()  # ids of unknown IEs with criticality notify that decoding skipped

    @property
    def procedure(self) -> str:
        return codec().procedure_name[codec().messages[self.name][0]]

    def get(self, ie: str, default=None):
        return self.ies.get(ie, default)

    @property
    def request_id(self) -> tuple[int, int] | None:
        r = self.ies.get("RICrequestID")
        return None if r is None else (int(r["ricRequestorID"]), int(r["ricInstanceID"]))


def _type_name(t) -> str:
    return t._tr._name if getattr(t, "_tr", None) is not None else t._name


def _one_line(exc: Exception) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:200]


def _is_field(t) -> bool:
    """A ProtocolIE-Field / SingleContainer: SEQUENCE {id, criticality, value (open, by table)}."""
    return (t.TYPE == "SEQUENCE" and list(t._cont.keys()) == ["id", "criticality", "value"]
            and t._cont["value"]._const_tab is not None)


def _field_ies(t) -> list[dict]:
    return list(t._cont["value"]._const_tab._val.root)


class Codec:
    """The compiled O-RAN E2AP: its procedures, each message's IE set, and the value mapping."""

    def __init__(self):
        from pycrate_asn1dir import E2AP  # the live extra (ImportError without it)
        from pycrate_core.charpy import Charpy
        self._Charpy = Charpy
        self.pdu = E2AP.E2AP_PDU_Descriptions.E2AP_PDU
        # pycrate's PER codec keeps state in class attributes: one encode/decode at a time per process
        self.lock = threading.Lock()
        consts = E2AP.E2AP_Constants
        self.ie_name: dict[int, str] = {}
        for attr in dir(consts):  # the ProtocolIE-ID values id-<name> (not the procedure codes)
            obj = getattr(consts, attr)
            if attr.startswith("id_") and getattr(obj, "_tr", None) is not None and obj._tr._name == "ProtocolIE-ID":
                if obj._val in self.ie_name:
                    raise E2apError(f"E2AP module: IE id {obj._val} named twice")
                self.ie_name[obj._val] = obj._name[3:]
        self.procedures: dict[int, dict] = {}  # code -> {criticality, outcome: message name}
        self.procedure_name: dict[int, str] = {}
        self.messages: dict[str, tuple[int, str]] = {}  # message -> (procedure code, outcome)
        self.message_types: dict[str, object] = {}
        for proc in E2AP.E2AP_PDU_Descriptions.E2AP_ELEMENTARY_PROCEDURES._val.root:
            code = int(proc["procedureCode"])
            entry = {"criticality": proc["criticality"]}
            for key, outcome in OUTCOMES.items():
                if key in proc:
                    name = _type_name(proc[key])
                    entry[outcome] = name
                    self.messages[name] = (code, outcome)
                    self.message_types[name] = proc[key]
            self.procedures[code] = entry
            first = entry["initiatingMessage"]
            self.procedure_name[code] = first[:-len("Request")] if first.endswith("Request") else first

    @cached_property
    def message_ies(self) -> dict[str, dict[str, IE]]:
        """message -> {IE name: IE} in the set's order."""
        out = {}
        for name, t in self.message_types.items():
            fld = t._cont["protocolIEs"]._cont
            out[name] = {self.ie_name[int(e["id"])]: IE(int(e["id"]), self.ie_name[int(e["id"])], e["criticality"],
                                                         e["presence"], e["Value"]) for e in _field_ies(fld)}
        return out

    # --- values: ours <-> the codec's ----------------------------------------------------------
    def to_codec(self, t, v, where: str):
        kind = t.TYPE
        if kind == "SEQUENCE OF":
            if not isinstance(v, (list, tuple)):
                raise E2apError(f"{where}: expected a list, got {type(v).__name__}")
            el = t._cont
            if _is_field(el):
                [item] = _field_ies(el)  # every E2AP list of single containers has one item IE
                return [{"id": int(item["id"]), "criticality": item["criticality"],
                         "value": (_type_name(item["Value"]), self.to_codec(item["Value"], x, f"{where} item"))}
                        for x in v]
            return [self.to_codec(el, x, f"{where} item") for x in v]
        if kind == "SEQUENCE":
            if not isinstance(v, dict):
                raise E2apError(f"{where}: expected a mapping, got {type(v).__name__}")
            unknown = set(v) - set(t._cont.keys())
            if unknown:
                raise E2apError(f"{where}: no component {sorted(unknown)[0]!r} in {_type_name(t)}")
            return {k: self.to_codec(t._cont[k], x, f"{where}.{k}") for k, x in v.items()}
        if kind == "CHOICE":
            if not (isinstance(v, tuple) and len(v) == 2 and v[0] in t._cont):
                raise E2apError(f"{where}: expected (alternative, value) of {_type_name(t)}, got {v!r:.80}")
            return (v[0], self.to_codec(t._cont[v[0]], v[1], f"{where}.{v[0]}"))
        return v

    def from_codec(self, t, v, where: str, notify: list):
        kind = t.TYPE
        if kind == "SEQUENCE OF":
            el = t._cont
            if _is_field(el):
                known = {int(e["id"]): e for e in _field_ies(el)}
                out = []
                for x in v:
                    e = self._known(known, x, where, notify)
                    if e is not None:
                        out.append(self.from_codec(e["Value"], x["value"][1], f"{where} item", notify))
                return out
            return [self.from_codec(el, x, f"{where} item", notify) for x in v]
        if kind == "SEQUENCE":
            return {k: self.from_codec(t._cont[k], x, f"{where}.{k}", notify) for k, x in v.items()}
        if kind == "CHOICE":
            return (v[0], self.from_codec(t._cont[v[0]], v[1], f"{where}.{v[0]}", notify))
        return v

    @staticmethod
    def _known(known: dict, x: dict, where: str, notify: list):
        """The IE definition of field ``x``, or None for an unknown IE the rules let pass."""
        e = known.get(int(x["id"]))
        if e is not None and not str(x["value"][0]).startswith("_unk_"):
            return e
        if x["criticality"] == "reject":
            raise E2apError(f"{where}: unknown IE id {x['id']} with criticality reject")
        if x["criticality"] == "notify":
            notify.append(int(x["id"]))
        return None

    # --- PDUs ----------------------------------------------------------------------------------
    def encode(self, msg: E2Message) -> bytes:
        if msg.name not in self.messages:
            raise E2apError(f"unknown E2AP message {msg.name!r}")
        table = self.message_ies[msg.name]
        unknown = set(msg.ies) - set(table)
        if unknown:
            raise E2apError(f"{msg.name}: no IE {sorted(unknown)[0]!r} in this message")
        fields = []
        for name, ie in table.items():
            if name not in msg.ies:
                if ie.mandatory:
                    raise E2apError(f"{msg.name}: mandatory IE {name} (id {ie.id}) missing")
                continue
            value = self.to_codec(ie.type, msg.ies[name], f"{msg.name}.{name}")
            fields.append({"id": ie.id, "criticality": ie.criticality, "value": (ie.type_name, value)})
        code, outcome = self.messages[msg.name]
        val = (outcome, {"procedureCode": code, "criticality": self.procedures[code]["criticality"],
                         "value": (msg.name, {"protocolIEs": fields})})
        try:
            with self.lock:
                self.pdu.set_val(val)
                return self.pdu.to_aper()
        except Exception as exc:  # pycrate raises ASN1ObjErr and others on values out of constraint
            raise E2apError(f"cannot encode {msg.name}: {_one_line(exc)}") from None

    def decode(self, data: bytes) -> E2Message:
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise E2apError(f"expected bytes, got {type(data).__name__}")
        data = bytes(data)
        if not data:
            raise E2apError("empty E2AP PDU")
        try:
            with self.lock:
                char = self._Charpy(data)
                self.pdu.from_aper(char)
                left = char.len_bit()
                outcome, pdu = self.pdu.get_val()
        except Exception as exc:  # truncated or malformed input: ASN1 / Charpy errors, IndexError, ...
            raise E2apError(f"E2AP-PDU: not a valid E2AP-PDU ({_one_line(exc)})") from None
        if left >= 8:
            raise E2apError(f"E2AP-PDU: {left // 8} byte(s) after the PDU")
        code = int(pdu["procedureCode"])
        name, body = pdu["value"]
        if name.startswith("_unk_") or name not in self.messages:
            raise E2apError(f"E2AP-PDU: procedure code {code} has no {outcome}")
        table = {ie.id: ie for ie in self.message_ies[name].values()}
        ies, notify = {}, []
        for f in body["protocolIEs"]:
            known = self._known({i: {"Value": ie.type} for i, ie in table.items()}, f, name, notify)
            if known is None:
                continue
            ie = table[int(f["id"])]
            if ie.name in ies:
                raise E2apError(f"{name}: IE {ie.name} (id {ie.id}) twice")
            ies[ie.name] = self.from_codec(ie.type, f["value"][1], f"{name}.{ie.name}", notify)
        for ie in self.message_ies[name].values():
            if ie.mandatory and ie.name not in ies:
                raise E2apError(f"{name}: mandatory IE {ie.name} (id {ie.id}) missing")
        return E2Message(name, ies, tuple(notify))


@lru_cache(maxsize=1)
def codec() -> Codec:
    return Codec()


def encode(msg: E2Message) -> bytes:
    """The E2AP-PDU of ``msg`` (aligned PER)."""
    return codec().encode(msg)


def decode(data: bytes) -> E2Message:
    """Parse an E2AP-PDU; :class:`E2apError` on anything else."""
    return codec().decode(data)


# --- builders for the messages the sensing plane exchanges ----------------------------------

PLMN = b"\x00\xf1\x10"  # MCC 001, MNC 01 (test network)
AMF_NAME = "isac-emulated-core"  # the NG interface the emulated gNB declares as its E2 node component


def request_id(requestor: int, instance: int) -> dict:
    return {"ricRequestorID": int(requestor), "ricInstanceID": int(instance)}


def global_gnb_id(gnb_id: int) -> tuple:
    """A 24-bit gNB identifier in the test PLMN (GlobalE2node-ID)."""
    return ("gNB", {"global-gNB-ID": {"plmn-id": PLMN, "gnb-id": ("gnb-ID", (int(gnb_id), 24))}})


def global_ric_id(ric_id: int = 1) -> dict:
    return {"pLMN-Identity": PLMN, "ric-ID": (int(ric_id), 20)}


def cause(group: str, value: str) -> tuple:
    return (group, value)


def component_id() -> tuple:
    return ("e2nodeComponentInterfaceTypeNG", {"amf-name": AMF_NAME})


def component_config_addition() -> list[dict]:
    """IE 50 of E2 SETUP REQUEST: the E2 node's one component, its NG interface (no captured
    NGAP exchange: empty request and response parts)."""
    return [{"e2nodeComponentInterfaceType": "ng", "e2nodeComponentID": component_id(),
             "e2nodeComponentConfiguration": {"e2nodeComponentRequestPart": b"", "e2nodeComponentResponsePart": b""}}]


def component_config_ack(added: list[dict]) -> list[dict]:
    """IE 52 of E2 SETUP RESPONSE: every added component acknowledged."""
    return [{"e2nodeComponentInterfaceType": c["e2nodeComponentInterfaceType"], "e2nodeComponentID": c["e2nodeComponentID"],
             "e2nodeComponentConfigurationAck": {"updateOutcome": "success"}} for c in added]


def node_id_text(node_id) -> str:
    """A GlobalE2node-ID for a log line (``gNB 0xe2``), whatever its form."""
    try:
        kind, body = node_id
        return f"{kind} {body['global-gNB-ID']['gnb-id'][1][0]:#x}"
    except (TypeError, KeyError, IndexError, ValueError):
        return repr(node_id)[:80]


TRIGGERING = {"initiatingMessage": "initiating-message", "successfulOutcome": "successful-outcome",
              "unsuccessfulOutcome": "unsuccessfull-outcome"}  # E2AP's TriggeringMessage (its spelling)


def error_indication(msg: E2Message) -> E2Message:
    """The ERROR INDICATION that reports the unknown ``notify`` IEs of ``msg`` (E2AP §10.3.5):
    criticality diagnostics naming the procedure and each IE as not understood."""
    code, outcome = codec().messages[msg.name]
    diag = {"procedureCode": code, "triggeringMessage": TRIGGERING[outcome],
            "procedureCriticality": codec().procedures[code]["criticality"],
            "iEsCriticalityDiagnostics": [{"iECriticality": "notify", "iE-ID": i, "typeOfError": "not-understood"}
                                          for i in msg.notify]}
    ies = {"CriticalityDiagnostics": diag}
    if msg.request_id is not None:
        ies["RICrequestID"] = msg.get("RICrequestID")
    return E2Message("ErrorIndication", ies)
