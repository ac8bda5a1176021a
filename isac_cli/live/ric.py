"""The Near-RT RIC relay process: E2 nodes on one port, xApps on another, E2AP on both.

* E2 node side: answers E2 SETUP (accepting the RAN functions it is offered, SM-SENS among
  them), relays the node's SUBSCRIPTION / DELETE outcomes to the xApp that asked, and routes each
  RIC INDICATION by its RIC request id to the subscribing xApp (the PDU is decoded to route and
  validate it, and forwarded as received).
* xApp side: a RIC SUBSCRIPTION REQUEST goes to the node offering the RAN function (no node yet:
  RIC SUBSCRIPTION FAILURE, cause system-not-ready, and the xApp retries); a DELETE likewise.
  With several E2 nodes (one gNB per cell) the xApp names the node it subscribes at by a routing
  prefix before the E2AP PDU, :data:`MEID_PREFIX` + the node's 24-bit gNB id (u32, big-endian):
  the role of the managed-element id (MEID) that an O-RAN RIC's internal messaging carries beside
  E2AP, since E2AP itself has no node address (an E2 connection is one node's). Routes are keyed by
  RIC request id, so the xApp gives each node's subscription its own (the instance id).
  When an xApp disconnects (or is killed) the RIC deletes its subscriptions at the node, so the
  node stops sending for it; a restarted xApp subscribes again.

Every frame that is not a valid E2AP PDU of the subset, or not one this side may send, is rejected
with one line and the RIC keeps serving (a bad length or truncated frame closes that connection
only). Single-threaded asyncio.
"""

from __future__ import annotations

import asyncio
import socket
from dataclasses import dataclass, field

from . import admission, e2ap
from .e2ap import E2apError, E2Message
from .framing import Closed, FrameError, frame, read_frame
from .proc import Log, Spec, fatal, install_signals, say

log = Log("ric")

MEID_PREFIX = b"ISAC-MEID"  # + u32 gNB id: the E2 node an xApp's request is addressed to


def route_to(gnb_id: int, pdu: bytes) -> bytes:
    """An xApp's E2AP PDU addressed to the E2 node with 24-bit gNB id ``gnb_id``."""
    return MEID_PREFIX + int(gnb_id).to_bytes(4, "big") + pdu


def split_route(data: bytes) -> tuple[int | None, bytes]:
    """(addressed gNB id or None, E2AP PDU) of a frame from an xApp."""
    if data[:len(MEID_PREFIX)] != MEID_PREFIX:
        return None, data
    n = len(MEID_PREFIX)
    if len(data) < n + 4:
        raise E2apError("a routing prefix without its gNB id")
    return int.from_bytes(data[n:n + 4], "big"), data[n + 4:]


@dataclass(eq=False)
class Peer:
    kind: str  # "node" | "xapp"
    name: str
    writer: asyncio.StreamWriter
    functions: dict[int, int] = field(default_factory=dict)  # node: RAN function id -> revision
    gnb_id: int | None = None  # node: its 24-bit gNB id, from E2 SETUP

    async def send(self, data: bytes) -> None:
        self.writer.write(frame(data))
        await self.writer.drain()


@dataclass(eq=False)
class Route:
    xapp: Peer
    node: Peer
    function: int
    active: bool = False
    deleting: bool = False  # deleted by the RIC itself (xApp gone): the node's answer is not relayed
    indications: int = 0


class Ric:
    def __init__(self, secret: bytes | None = None, node_id: int = 0xE2, num_nodes: int = 1):
        self.secret = secret  # None: started without a supervisor (admission by node id alone)
        # the run's declared E2 nodes: gNB ids node_id .. node_id + num_nodes - 1 (one per cell)
        self.node_ids = {int(node_id) + k: e2ap.global_gnb_id(int(node_id) + k) for k in range(int(num_nodes))}
        self.refused = 0
        self.nodes: list[Peer] = []
        self.routes: dict[tuple[int, int], Route] = {}
        self.relayed = 0
        self.rejected = 0
        self.peers: set[Peer] = set()

    # --- connections ---------------------------------------------------------------------
    async def serve(self, kind: str, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        host, port = writer.get_extra_info("peername")[:2]
        peer = Peer(kind, f"{kind} {host}:{port}", writer)
        self.peers.add(peer)
        try:
            if self.secret is not None and not await self.admit(peer, reader):
                self.peers.discard(peer)
                writer.close()
                return
            while True:
                try:
                    data = await read_frame(reader)
                except Closed:
                    break
                except FrameError as exc:
                    self.rejected += 1
                    log(f"rejected a frame from {peer.name}: {exc}; closing that connection")
                    break
                target = None
                try:
                    if kind == "xapp":
                        target, data = split_route(data)
                    msg = e2ap.decode(data)
                except E2apError as exc:
                    self.rejected += 1
                    log(f"rejected a frame from {peer.name}: {exc}")
                    continue
                if msg.notify:  # unknown IEs of criticality notify: skipped, and reported (E2AP 10.3.5)
                    log(f"{msg.name} from {peer.name}: unknown IE(s) {list(msg.notify)} (notify) skipped; "
                        "ERROR INDICATION sent")
                    await peer.send(e2ap.encode(e2ap.error_indication(msg)))
                try:
                    await (self.from_node(peer, msg, data) if kind == "node" else self.from_xapp(peer, msg, target))
                except (ConnectionError, OSError) as exc:
                    log(f"could not forward {msg.name} from {peer.name}: {exc}")
        except (ConnectionError, OSError) as exc:
            log(f"{peer.name}: connection lost ({exc})")
        except asyncio.CancelledError:  # the RIC is stopping
            self.peers.discard(peer)
            writer.close()
            return
        self.peers.discard(peer)
        await self.gone(peer)
        writer.close()

    async def admit(self, peer: Peer, reader: asyncio.StreamReader) -> bool:
        """The admission challenge (:mod:`.admission`): the peer must answer with the run's secret
        before any E2AP; an E2 SETUP sent instead gets an E2 SETUP FAILURE. One line if refused."""
        payload, nonce = admission.challenge()
        await peer.send(payload)
        try:
            got = await asyncio.wait_for(read_frame(reader), timeout=10.0)
        except (Closed, FrameError, asyncio.TimeoutError, ConnectionError, OSError) as exc:
            self.refused += 1
            log(f"refused {peer.name}: no answer to the admission challenge ({type(exc).__name__})")
            return False
        if admission.verify(self.secret, peer.kind, nonce, got):
            return True
        self.refused += 1
        try:
            msg = e2ap.decode(got)
        except E2apError:
            msg = None
        if msg is not None and msg.name == "E2setupRequest":
            await self._setup_failure(peer, msg, ("protocol", "message-not-compatible-with-receiver-state"))
        log(f"refused {peer.name}: not one of this run's processes (it did not answer the admission "
            f"challenge{'; sent ' + msg.name if msg is not None else ''})")
        return False

    async def _setup_failure(self, peer: Peer, msg: E2Message, cause: tuple) -> None:
        try:
            await peer.send(e2ap.encode(E2Message("E2setupFailure", {"TransactionID": msg.get("TransactionID"),
                                                                      "Cause": e2ap.cause(*cause)})))
        except (ConnectionError, OSError):
            pass

    async def gone(self, peer: Peer) -> None:
        if peer.kind == "node":
            if peer in self.nodes:
                self.nodes.remove(peer)
                log(f"E2 node {peer.name} disconnected")
            for rid, r in list(self.routes.items()):
                if r.node is peer:
                    del self.routes[rid]
            return
        mine = [(rid, r) for rid, r in self.routes.items() if r.xapp is peer]
        if mine:
            log(f"{peer.name} disconnected: deleting its {len(mine)} subscription(s) at the E2 node")
        for rid, r in mine:
            r.deleting = True
            try:
                await r.node.send(e2ap.encode(E2Message("RICsubscriptionDeleteRequest", {
                    "RICrequestID": e2ap.request_id(*rid), "RANfunctionID": r.function})))
            except (ConnectionError, OSError):
                self.routes.pop(rid, None)

    # --- E2 node side --------------------------------------------------------------------
    async def from_node(self, node: Peer, msg: E2Message, data: bytes) -> None:
        if msg.name == "E2setupRequest":
            gid = next((k for k, v in self.node_ids.items() if v == msg.get("GlobalE2node-ID")), None)
            taken = any(n.gnb_id == gid and n is not node for n in self.nodes)
            if gid is None or taken:
                self.refused += 1
                await self._setup_failure(node, msg, ("misc", "unspecified"))
                log(f"refused E2 SETUP from {node.name}: global E2 node id "
                    f"{e2ap.node_id_text(msg.get('GlobalE2node-ID'))} "
                    + ("is already connected" if taken else "is not one of this run's declared nodes"))
                return
            node.gnb_id = gid
            funcs = {f["ranFunctionID"]: f["ranFunctionRevision"] for f in msg.get("RANfunctionsAdded")}
            node.functions = funcs
            if node not in self.nodes:
                self.nodes.append(node)
            await node.send(e2ap.encode(E2Message("E2setupResponse", {
                "TransactionID": msg.get("TransactionID"), "GlobalRIC-ID": e2ap.global_ric_id(1),
                "RANfunctionsAccepted": [{"ranFunctionID": f, "ranFunctionRevision": r} for f, r in funcs.items()],
                "E2nodeComponentConfigAdditionAck": e2ap.component_config_ack(msg.get("E2nodeComponentConfigAddition"))})))
            log(f"E2 SETUP from {node.name}: RAN function(s) {sorted(funcs)} accepted")
            return
        if node not in self.nodes:
            self.rejected += 1
            log(f"rejected {msg.name} from {node.name}: no E2 SETUP yet")
            return
        rid = msg.request_id
        route = self.routes.get(rid) if rid is not None else None
        if msg.name == "RICindication":
            if route is None or not route.active or route.deleting:
                return  # a subscription being deleted: the node may still send a few
            route.indications += 1
            self.relayed += 1
            try:
                await route.xapp.send(data)
            except (ConnectionError, OSError):
                pass  # the xApp is going; gone() deletes its subscriptions
            return
        if msg.name in ("RICsubscriptionResponse", "RICsubscriptionFailure", "RICsubscriptionDeleteResponse",
                        "RICsubscriptionDeleteFailure"):
            if route is None:
                log(f"ignored {msg.name} for unknown RIC request id {rid}")
                return
            if msg.name == "RICsubscriptionResponse":
                route.active = True
            if msg.name != "RICsubscriptionResponse":
                self.routes.pop(rid, None)
            if route.deleting:
                log(f"subscription {rid} deleted at {node.name} ({route.indications} indication(s) relayed)")
                return
            await route.xapp.send(data)
            return
        self.rejected += 1
        log(f"rejected {msg.name} from {node.name}: not a message an E2 node sends here")

    # --- xApp side -----------------------------------------------------------------------
    async def from_xapp(self, xapp: Peer, msg: E2Message, target: int | None = None) -> None:
        """``target``: the gNB id the xApp addressed (routing prefix), None for any node."""
        rid, fn = msg.request_id, msg.get("RANfunctionID")
        if msg.name == "RICsubscriptionRequest":
            node = next((n for n in self.nodes if fn in n.functions and target in (None, n.gnb_id)), None)
            if node is None or rid in self.routes:
                cause = ("ricRequest", "system-not-ready") if node is None else ("ricRequest", "duplicate-action")
                await xapp.send(e2ap.encode(E2Message("RICsubscriptionFailure", {
                    "RICrequestID": msg.get("RICrequestID"), "RANfunctionID": fn, "Cause": cause})))
                return
            self.routes[rid] = Route(xapp, node, fn)
            await node.send(e2ap.encode(msg))
            log(f"RIC SUBSCRIPTION {rid} from {xapp.name} -> {node.name}")
            return
        if msg.name == "RICsubscriptionDeleteRequest":
            route = self.routes.get(rid)
            if route is None or route.xapp is not xapp:
                await xapp.send(e2ap.encode(E2Message("RICsubscriptionDeleteFailure", {
                    "RICrequestID": msg.get("RICrequestID"), "RANfunctionID": fn,
                    "Cause": ("ricRequest", "request-id-unknown")})))
                return
            await route.node.send(e2ap.encode(msg))
            log(f"RIC SUBSCRIPTION DELETE {rid} from {xapp.name} ({route.indications} indication(s) relayed)")
            return
        self.rejected += 1
        log(f"rejected {msg.name} from {xapp.name}: not a message an xApp sends here")


async def _amain(spec: Spec) -> int:
    loop = asyncio.get_running_loop()
    stop_event = asyncio.Event()

    def on_term():
        if not loop.is_closed():
            loop.call_soon_threadsafe(stop_event.set)

    install_signals(on_term)
    ric = Ric(admission.read_secret(spec.extra), spec.e2_node_id, spec.num_cells)
    fds = spec.extra.get("fds", {})

    async def listen(kind: str, fd_key: str, port: int):
        cb = (lambda r, w: ric.serve(kind, r, w))
        if fd_key in fds:  # a listening socket the supervisor bound (and handed over)
            return await asyncio.start_server(cb, sock=socket.socket(fileno=fds[fd_key]))
        return await asyncio.start_server(cb, spec.host, port)

    e2 = await listen("node", "e2", spec.ric_e2_port)
    xa = await listen("xapp", "xapp", spec.ric_xapp_port)
    e2_port = e2.sockets[0].getsockname()[1]
    xa_port = xa.sockets[0].getsockname()[1]
    say(f"ready e2={e2_port} xapp={xa_port}")
    log(f"listening: E2 nodes on {spec.host}:{e2_port}, xApps on {spec.host}:{xa_port} (TCP, length-prefixed)")
    await stop_event.wait()
    e2.close()
    xa.close()
    for peer in list(ric.peers):  # end the open connections before the loop goes
        peer.writer.close()
    await asyncio.sleep(0.05)
    log(f"stopped: {ric.relayed} indication(s) relayed, {ric.rejected} frame(s) rejected, {ric.refused} "
        "connection(s) or E2 SETUP(s) refused")
    return 0


def main(spec: Spec) -> int:
    try:
        return asyncio.run(_amain(spec))  # asyncio.run cancels and awaits what is left at the end
    except Exception as exc:
        return fatal(log, exc)
