"""The gNB process: channel emulation and sensing CPI by CPI, its E2 agent, the direct queue.

The sensing itself is :class:`isac_cli.campaign.stages.SensingSource`, the class the batch stage
(:func:`~isac_cli.campaign.stages.compute_sensing`) drives in a loop: the same emulator, pipeline,
SM-SENS limits, codec round trip and rows, so its tables are those of the batch stage (a test
compares them byte for byte); here it runs on the radio clock with the transports in between.

Per CPI: the channel estimates are emulated (the radio's SRS accumulation), the process waits for
the CPI's end in radio time (``--pace radio``: the first CPI ends one T_CPI after the first
subscriber, or after the launcher's common epoch plus this run's slot when runs share the host,
:attr:`~.proc.Spec.num_slots`; ``--pace max``: no wait), then per pair: sensing pipeline (stage 2, timed), the
gNB-side timestamp (CLOCK_MONOTONIC, ``gnb_ns``), and the report goes out on every transport:
one RIC INDICATION per subscription (:class:`E2Agent`) and one frame per queue client
(:class:`QueueServer`), both carrying the same header and timestamp. With both transports the
order alternates by CPI so neither path always pays for the other's send. A CPI lost whole
(``impairments.cpi_drop_probability``) is sent as an empty report flagged ``dropped``: the xApp
steps its tracker through it, as the batch tracker does.

In a run with several cells there is one gNB process per cell (:attr:`~.proc.Spec.cell`), each its
own E2 node (global gNB id ``e2_node_id + cell``) sensing its own pairs with its own streams
(:class:`SensingSource` with ``cell=``): exactly the batch stage's per-cell sources. Cell 0's
process writes the truth and the run's meta to the track store; each process writes its own
tables under ``.cells/<cell>/``, which the supervisor merges as the batch stage merges its
sources' (:func:`~isac_cli.campaign.stages.merge_cell_tables`).

The stream starts when the transports have a receiver (an E2 subscription, a queue client, or
both); a subscriber that goes away is dropped and the gNB carries on at its pace; one that comes
back resubscribes and receives from the next CPI on.
"""

from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from . import admission, e2ap, e2sm
from .e2ap import E2apError, E2Message
from .framing import close_socket, frame, frames, recv_frame, send_frame, Closed, FrameError
from ..campaign.stages import SensingSource
from .proc import Log, Spec, Stop, fatal, hold_until, install_signals, load_run, say
from ..campaign.store import run_id

log = Log("gnb")


@dataclass
class Subscription:
    request_id: tuple[int, int]
    action_id: int
    fmt: str
    sn: int = 0


class E2Agent:
    """The gNB's E2 agent: E2 SETUP with the RIC, then RIC SUBSCRIPTION / DELETE for SM-SENS, and
    one RIC INDICATION per report for every subscription."""

    def __init__(self, host: str, port: int, ran_function_definition: bytes, on_change, timeout_s: float,
                 secret: bytes | None = None, node_id: int = 0xE2):
        self.subs: dict[tuple[int, int], Subscription] = {}
        self.lock = threading.Lock()
        self.send_lock = threading.Lock()
        self.on_change = on_change
        self.setup_done = threading.Event()
        self.closed = threading.Event()
        self.sent = 0
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self.sock = socket.create_connection((host, port), timeout=5.0)
                break
            except OSError as exc:
                if time.monotonic() > deadline:
                    raise ConnectionError(f"cannot reach the RIC at {host}:{port} ({exc.strerror or exc})") from None
                time.sleep(0.1)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if secret is not None:  # the RIC's admission challenge comes first (live.admission)
            self.sock.settimeout(timeout_s)
            try:
                send_frame(self.sock, admission.answer(secret, "node", recv_frame(self.sock)))
            except (OSError, ValueError, Closed, FrameError) as exc:
                raise ConnectionError(f"the RIC at {host}:{port} did not admit this E2 node: {exc}") from None
        self.sock.settimeout(None)
        self.reader = threading.Thread(target=self._read, daemon=True, name="e2-agent")
        self.reader.start()
        self._send(E2Message("E2setupRequest", {
            "TransactionID": 1, "GlobalE2node-ID": e2ap.global_gnb_id(node_id),
            "RANfunctionsAdded": [{"ranFunctionID": e2sm.RAN_FUNCTION_ID, "ranFunctionDefinition": ran_function_definition,
                                   "ranFunctionRevision": e2sm.RAN_FUNCTION_REVISION,
                                   "ranFunctionOID": e2sm.RAN_FUNCTION_OID}],
            "E2nodeComponentConfigAddition": e2ap.component_config_addition()}))
        if not self.setup_done.wait(timeout_s):
            raise TimeoutError(f"no E2 SETUP RESPONSE from the RIC within {timeout_s:g} s")

    def _send(self, msg: E2Message) -> None:
        data = frame(e2ap.encode(msg))
        with self.send_lock:
            self.sock.sendall(data)

    def _read(self) -> None:
        for data in frames(self.sock, lambda exc: log(f"E2 connection to the RIC lost: {exc}"),
                           lambda: log("the RIC closed the E2 connection")):
            try:
                self._handle(e2ap.decode(data))
            except E2apError as exc:
                log(f"rejected a frame from the RIC: {exc}")
        self.closed.set()
        self.on_change()

    def _handle(self, msg: E2Message) -> None:
        if msg.name == "E2setupResponse":
            accepted = [f["ranFunctionID"] for f in msg.get("RANfunctionsAccepted", [])]
            if e2sm.RAN_FUNCTION_ID not in accepted:
                log(f"E2 SETUP: the RIC did not accept RAN function {e2sm.RAN_FUNCTION_ID} (accepted {accepted})")
            self.setup_done.set()
        elif msg.name == "E2setupFailure":
            log(f"E2 SETUP FAILURE: cause {msg.get('Cause')}")
        elif msg.name == "RICsubscriptionRequest":
            self._subscribe(msg)
        elif msg.name == "RICsubscriptionDeleteRequest":
            rid, fn = msg.request_id, msg.get("RANfunctionID")
            with self.lock:
                gone = self.subs.pop(rid, None)
            if gone is None:
                self._send(E2Message("RICsubscriptionDeleteFailure", {
                    "RICrequestID": msg.get("RICrequestID"), "RANfunctionID": fn,
                    "Cause": e2ap.cause("ricRequest", "request-id-unknown")}))
                return
            self._send(E2Message("RICsubscriptionDeleteResponse", {"RICrequestID": msg.get("RICrequestID"),
                                                                   "RANfunctionID": fn}))
            log(f"subscription {rid} deleted after {gone.sn} indication(s)")
            self.on_change()
        else:
            log(f"ignored an unexpected {msg.name} from the RIC")

    def _subscribe(self, msg: E2Message) -> None:
        rid, fn = msg.request_id, msg.get("RANfunctionID")
        head = {"RICrequestID": msg.get("RICrequestID"), "RANfunctionID": fn}
        if fn != e2sm.RAN_FUNCTION_ID:
            self._send(E2Message("RICsubscriptionFailure", {**head, "Cause": e2ap.cause("ricRequest",
                                                                                        "ran-function-id-invalid")}))
            return
        details = msg.get("RICsubscriptionDetails")
        admitted, not_admitted, sub = [], [], None
        try:
            periods = e2sm.decode_event_trigger(details["ricEventTriggerDefinition"])
        except ValueError:
            periods = 0
        for a in details["ricAction-ToBeSetup-List"]:
            ok = a["ricActionType"] == "report" and periods == 1 and sub is None
            fmt = None
            if ok:
                try:
                    fmt = e2sm.decode_action_definition(a.get("ricActionDefinition", e2sm.action_definition("plain")))
                except ValueError:
                    ok = False
            if ok:
                sub = Subscription(rid, a["ricActionID"], fmt)
                admitted.append({"ricActionID": a["ricActionID"]})
            else:
                not_admitted.append({"ricActionID": a["ricActionID"],
                                     "cause": e2ap.cause("ricRequest", "action-not-supported")})
        with self.lock:
            dup = rid in self.subs
        if sub is None or dup:
            cause = "duplicate-action" if dup else "action-not-supported"
            self._send(E2Message("RICsubscriptionFailure", {**head, "Cause": e2ap.cause("ricRequest", cause)}))
            return
        ies = {**head, "RICactions-Admitted": admitted}
        if not_admitted:
            ies["RICactions-NotAdmitted"] = not_admitted
        with self.lock:
            self.subs[rid] = sub
        self._send(E2Message("RICsubscriptionResponse", ies))
        log(f"subscription {rid} admitted (action {sub.action_id}, payload {sub.fmt})")
        self.on_change()

    @property
    def num_subscriptions(self) -> int:
        with self.lock:
            return len(self.subs)

    def indicate(self, report, header: e2sm.IndicationHeader, limits, plain: bytes) -> None:
        """One RIC INDICATION per subscription (encoded in its payload format)."""
        with self.lock:
            subs = list(self.subs.values())
        cache: dict[str, tuple[bytes, bytes]] = {"plain": (e2sm.encode_header(header, "plain"), plain)}
        for s in subs:
            if s.fmt not in cache:
                cache[s.fmt] = (e2sm.encode_header(header, s.fmt), e2sm.encode_report(report, limits, s.fmt))
            h, m = cache[s.fmt]
            s.sn = (s.sn + 1) % 65536
            try:
                self._send(E2Message("RICindication", {
                    "RICrequestID": e2ap.request_id(*s.request_id), "RANfunctionID": e2sm.RAN_FUNCTION_ID,
                    "RICactionID": s.action_id, "RICindicationSN": s.sn, "RICindicationType": "report",
                    "RICindicationHeader": h, "RICindicationMessage": m}))
                self.sent += 1
            except OSError as exc:
                raise ConnectionError(f"E2 connection to the RIC lost while sending ({exc.strerror or exc})") from None

    def close(self) -> None:
        close_socket(self.sock)


class QueueServer:
    """The direct path: a loopback listener; each connected xApp gets every report as one frame
    (plain indication header + SM-SENS report), no E2AP and no RIC hop."""

    def __init__(self, host: str, port: int, on_change, fd: int | None = None):
        # a listening socket the supervisor bound and handed over, or our own
        self.srv = socket.socket(fileno=fd) if fd is not None else socket.create_server((host, port))
        self.port = self.srv.getsockname()[1]
        self.clients: list[socket.socket] = []
        self.lock = threading.Lock()
        self.on_change = on_change
        self.sent = 0
        threading.Thread(target=self._accept, daemon=True, name="queue-accept").start()

    def _accept(self) -> None:
        while True:
            try:
                c, addr = self.srv.accept()
            except OSError:
                return
            c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self.lock:
                self.clients.append(c)
            log(f"queue client {addr[0]}:{addr[1]} connected")
            threading.Thread(target=self._watch, args=(c, addr), daemon=True).start()
            self.on_change()

    def _watch(self, c: socket.socket, addr) -> None:
        # the queue is one-way: anything the client sends is rejected; EOF means it left
        for _ in frames(c, lambda exc: None):
            log(f"rejected a frame from queue client {addr[0]}:{addr[1]}: the queue path is gNB -> xApp only")
        with self.lock:
            if c in self.clients:
                self.clients.remove(c)
        log(f"queue client {addr[0]}:{addr[1]} left")
        self.on_change()

    @property
    def num_clients(self) -> int:
        with self.lock:
            return len(self.clients)

    def send(self, header: e2sm.IndicationHeader, plain: bytes) -> None:
        data = frame(e2sm.encode_header(header, "plain") + plain)
        with self.lock:
            clients = list(self.clients)
        for c in clients:
            try:
                c.sendall(data)
                self.sent += 1
            except OSError:
                with self.lock:
                    if c in self.clients:
                        self.clients.remove(c)

    def close(self) -> None:
        self.srv.close()
        with self.lock:
            for c in self.clients:
                c.close()


def truth_rows(truth: pd.DataFrame, c: int) -> list[dict]:
    """The store's truth rows of CPI ``c``: one per target (the first pair's row)."""
    t = truth[truth.cpi == c].drop_duplicates("target")
    return [{k: r[k] for k in ("cpi", "t_s", "target", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "observable")}
            for r in t.to_dict("records")]


def run_meta(spec: Spec, camp, cfg, num_cpi: int, t_cpi: float) -> dict:
    """The run's description for the track store (every cell's gNB and UEs, pairs in run order)."""
    cells = [{"name": c.gnb.name, "gnb_m": list(c.gnb.position_m), "yaw_deg": float(c.gnb.yaw_deg),
              "ues": [{"name": u.name, "position_m": list(u.position_m)} for u in c.ues]} for c in cfg.cell_list]
    return {"run_id": run_id(camp.name, spec.configuration, spec.seed), "campaign": camp.name,
            "configuration": spec.configuration, "seed": spec.seed, "num_cpi": num_cpi, "t_cpi_s": t_cpi,
            "transport": spec.transport, "pace": spec.pace, "payload": spec.payload,
            "gnb_m": list(cfg.gnb.position_m), "ues": [{"name": u.name, "position_m": list(u.position_m)} for u in cfg.ues],
            "cells": cells, "targets": [t.name for t in cfg.targets], "scene": None, "config": cfg.model_dump(mode="json")}


def main(spec: Spec) -> int:
    stop = install_signals()
    agent = queue = store = None
    try:
        secret = admission.read_secret(spec.extra)
        if spec.cell:
            log.role = f"gnb{spec.cell + 1}"  # the supervisor's name for this cell's process
        camp, cfg = load_run(spec)
        # one seed per process: no later run to share the echoes with
        src = SensingSource(cfg.scenario(), cfg.sensing, camp.scene, spec.seed, cell=spec.cell, share_echoes=False)
        from ..campaign.stages import STAGES, run_stage
        from ..phy.sm_sens import DetectionReport, decode
        from .store import open_store

        lead = spec.cell == 0  # cell 0's process speaks for the run in the store
        rdmaps = bool(spec.extra.get("rdmaps"))  # a dashboard is attached: a heat-map per pair and CPI
        truth = run_stage(STAGES[0], cfg, camp.scene, spec.seed, {})["truth"] if lead else None  # the batch truth stage
        if lead or rdmaps:
            store = open_store(spec.store, spec.store_dir, run_id(camp.name, spec.configuration, spec.seed))
        if lead:
            meta = run_meta(spec, camp, cfg, src.num_cpi, src.t_cpi)
            meta["scene"] = _scene(camp.scene)
            store.put_meta(meta)
        changed = threading.Event()
        if spec.uses_queue:
            queue = QueueServer(spec.host, spec.gnb_queue_port, changed.set, spec.extra.get("fds", {}).get("queue"))
        if spec.ric_e2_port:
            agent = E2Agent(spec.host, spec.ric_e2_port, e2sm.ran_function_definition(
                src.num_pairs, src.t_cpi, src.num_cpi), changed.set, spec.start_timeout_s, secret, spec.e2_node_id + spec.cell)
        startup_ms = src.warm_up()  # outside the measured window: the latency tables carry no start-up
        say(f"ready queue={queue.port if queue else 0}")

        def receivers_ready() -> bool:
            return ((not spec.uses_e2 or (agent is not None and agent.num_subscriptions > 0)) and
                    (not spec.uses_queue or queue.num_clients > 0))

        deadline = time.monotonic() + spec.start_timeout_s
        while not receivers_ready():
            if stop.is_set():
                raise Stop()
            if agent is not None and agent.closed.is_set():
                raise ConnectionError("the RIC closed the E2 connection before any subscription")
            if time.monotonic() > deadline:
                raise TimeoutError(f"no receiver for transport {spec.transport!r} within {spec.start_timeout_s:g} s")
            changed.wait(0.1)
            changed.clear()
        period = spec.period_s(src.t_cpi)
        if spec.num_slots:  # concurrent runs: every stream starts on the launcher's common epoch, in its slot
            say("armed")
            t_start = _wait_go(stop) + spec.slot_offset_s(src.t_cpi)
        else:
            t_start = time.monotonic()
        log(f"stream starts: {src.num_cpi} CPI(s) x {src.num_pairs} pair(s)"
            + (f" of cell {spec.cell}" if spec.num_cells > 1 else "") + f", transport {spec.transport}, pace {spec.pace}"
            + (f", slot {spec.slot + 1} of {spec.num_slots} ({spec.slot_offset_s(src.t_cpi) * 1e3:.0f} ms into "
               "each period)" if spec.num_slots else ""))
        for c in range(src.num_cpi):
            if stop.is_set():
                raise Stop()
            if agent is not None and agent.closed.is_set():
                raise ConnectionError(f"the RIC closed the E2 connection at CPI {c}")
            t_s = src.t_s(c)
            got = src.channel(c)
            hold_until(t_start + (c + 1) * period, stop)
            if c == 0:
                first_ns = time.monotonic_ns()  # the stream's phase on the host clock (slotted runs' check)
            if got is None:  # lost whole: an empty report per pair, flagged
                for k in range(src.num_pairs):
                    rep = DetectionReport(int(round(t_s * 1e6)), src.pair_offset + k, ())
                    _emit(spec, agent, queue, src, rep, e2sm.IndicationHeader(c, t_s, time.monotonic_ns(), 0.0,
                                                                              src.num_pairs, True), c)
            else:
                hs, diag, channel_ms = got
                for k, received in enumerate(hs):
                    report, sdiag, sensing_ms, h = src.sense(c, k, received)
                    hdr = e2sm.IndicationHeader(c, t_s, time.monotonic_ns(), sensing_ms, src.num_pairs, False)
                    plain, enc_ms = _emit(spec, agent, queue, src, report, hdr, c)
                    td = time.perf_counter()
                    decoded = decode(plain)  # what the xApp decodes, as in the batch stage
                    codec_ms = enc_ms + (time.perf_counter() - td) * 1e3
                    src.record(c, k, h, decoded, sdiag, diag, len(plain), channel_ms, sensing_ms, codec_ms)
                    if rdmaps:  # after the report is out: the display's map costs the stream nothing
                        store.put_rdmap(c, src.pair_offset + k, _rd_map(src, h, src.pair_offset + k))
            if lead:
                store.put_truth(c, truth_rows(truth, c))
        log(f"stream done: {src.num_cpi} CPI(s); {agent.sent if agent else 0} RIC INDICATION(s), "
            f"{queue.sent if queue else 0} queue frame(s) sent")
        if spec.num_slots:  # the later slots' last CPIs are still being measured: write nothing until they end
            hold_until(t_start + src.num_cpi * period + (spec.num_slots - spec.slot) * period / spec.num_slots, stop)
            if stop.is_set():
                raise Stop()
        if spec.write_artifacts:
            if spec.num_cells > 1:  # the supervisor merges the cells' tables
                _write_artifacts(cell_dir(Path(spec.run_dir), spec.cell), src.tables())
                if lead:
                    _write_artifacts(Path(spec.run_dir), {"truth": truth})
            else:
                _write_artifacts(Path(spec.run_dir), {"truth": truth, **src.tables()})
        say(f"done sent_e2={agent.sent if agent else 0} sent_queue={queue.sent if queue else 0} "
            + (f"first_ns={first_ns} " if src.num_cpi else "") +
            f"startup_ms={int(round(startup_ms))}")
        # keep serving E2 (the xApp's SUBSCRIPTION DELETE) until the supervisor stops us
        while not stop.is_set():
            stop.wait(0.2)
        return 0
    except Stop:
        log("stopped")
        return 0
    except Exception as exc:  # one line, then the supervisor stops the others
        return fatal(log, exc)
    finally:
        for x in (agent, queue, store):
            if x is not None:
                try:
                    x.close()
                except Exception:
                    pass


def _emit(spec: Spec, agent, queue, src: SensingSource, report, hdr: e2sm.IndicationHeader, c: int):
    """Encode once and send on the run's transports (alternating order for both); returns
    (plain payload, its encoding time [ms])."""
    from ..phy.sm_sens import encode

    te = time.perf_counter()
    plain = encode(report, src.limits)
    enc_ms = (time.perf_counter() - te) * 1e3
    sends = []
    if spec.uses_e2 and agent is not None:
        sends.append(lambda: agent.indicate(report, hdr, src.limits, plain))
    if spec.uses_queue and queue is not None:
        sends.append(lambda: queue.send(hdr, plain))
    if c % 2:
        sends.reverse()
    for s in sends:
        s()
    return plain, enc_ms


def _wait_go(stop: threading.Event) -> float:
    """The common epoch [s, CLOCK_MONOTONIC] from the launcher's ``go EPOCH_NS`` line on stdin.

    No timeout of its own: the launcher bounds the start-up of the whole group, and a launcher
    that dies stops this process (:func:`~.proc.install_signals`); many runs starting on one core
    can take longer than a single run's start-up limit."""
    import sys

    got: list[str] = []
    arrived = threading.Event()

    def read():
        got.append(sys.stdin.readline())
        arrived.set()

    threading.Thread(target=read, daemon=True, name="go").start()
    while not arrived.wait(0.05):
        if stop.is_set():
            raise Stop()
    words = got[0].split()
    if len(words) != 2 or words[0] != "go" or not words[1].isdigit():
        raise ValueError(f"expected 'go EPOCH_NS' from the launcher on stdin, got {got[0].strip()!r}")
    return int(words[1]) / 1e9


def _scene(scene) -> dict:
    """What the dashboard draws of the scene: boundary and building footprints [m]."""
    return {"x_m": list(scene.boundary_x_m), "y_m": list(scene.boundary_y_m),
            "buildings": [{"name": b.name, "x_m": list(b.x_m), "y_m": list(b.y_m), "height_m": b.height_m}
                          for b in scene.buildings]}


def _rd_map(src: SensingSource, h, pair: int) -> dict:
    """The display's heat-map of one pair's CPI: the gNB's power map after clutter deflation
    over the detector's range bins (:meth:`~isac_cli.phy.pipeline.SensingPipeline.snapshot`)."""
    import numpy as np

    from .store import rd_record

    phy = src.phy
    pm = list(phy.snapshot(h).values())[-1]  # rank-K (or none when K = 0)
    n = phy.cfg.num_range_bins
    rb = np.asarray(phy.map_bins)
    range_m = np.where(rb > n // 2, rb - n, rb) * phy.range_bin_m
    return rd_record(pair, range_m, np.asarray(phy.doppler_mps), pm)


def cell_dir(run_dir: Path, cell: int) -> Path:
    """Where the gNB process of ``cell`` writes its tables in a multi-cell run."""
    return Path(run_dir) / ".cells" / str(int(cell))


def _write_artifacts(d: Path, tables: dict[str, pd.DataFrame]) -> None:
    """Each table as the batch store writes it (pyarrow, no index; atomic rename)."""
    from ..campaign.store import write_parquet

    for name, df in tables.items():
        write_parquet(df, d / f"{name}.parquet")
