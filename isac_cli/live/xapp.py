"""The xApp process: subscribes to SM-SENS through the RIC, runs the batch tracker, publishes.

The tracker is :class:`isac_cli.tracking.xapp.Tracker`, built and fed as the batch driver
(:func:`isac_cli.tracking.xapp.track_detections`) feeds it: once per CPI, in CPI order, at the
CPI time the gNB sends (``cpi_time_s``, the batch table's ``t_s``), with that CPI's non-empty
decoded reports. So a live run that receives every CPI yields the batch run's tracks.

Transports (``--transport``): ``e2`` (RIC INDICATIONs through the RIC), ``queue`` (the gNB's
direct loopback path), ``both`` (the tracker takes the E2 copy; the queue copy is timed and
checked to be the same report). Latency per report, on CLOCK_MONOTONIC of this host:
stage (3) = receipt, after E2AP and SM-SENS decoding here, minus the gNB's timestamp in the
header (taken when the sensing pipeline returned, before any encoding); stage (2) is the gNB's
pipeline time from the header; stage (4) = tracker step + track-store write of the CPI.

With several cells the xApp subscribes at each cell's E2 node (one RIC request id per node,
instance id = cell + 1, addressed by the RIC's routing prefix) and tracks a CPI once every cell's
reports of it are in (:class:`~.sequence.CpiSequencer`, one stream per cell): one tracker for
every pair of every cell, as in batch.

A received report that does not decode is rejected with one line (the CPI then lacks it and is
skipped with one line); the xApp keeps serving. It ends after the run's last CPI: RIC
SUBSCRIPTION DELETE, then the tracks / tracker_cpi / tracker_timing / latency tables.
"""

from __future__ import annotations

import queue as queue_mod
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from . import admission, e2ap, e2sm
from .e2ap import E2apError, E2Message
from .framing import close_socket, frames, recv_frame, send_frame, Closed, FrameError
from .proc import Log, Spec, Stop, fatal, hold_until, install_signals, load_run, say
from ..campaign.store import run_id
from ..phy.sm_sens import run_limits
from .sequence import CpiSequencer

log = Log("xapp")

LATENCY_COLUMNS = ["cpi", "t_s", "pair", "stage", "ms", "transport"]


@dataclass
class Received:
    path: str  # "e2" | "queue"
    header: e2sm.IndicationHeader
    report: object
    rx_ns: int
    payload: bytes  # the SM-SENS report as plain bytes (for the both-transport comparison)


def _connect(host: str, port: int, what: str, timeout_s: float) -> socket.socket:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            s = socket.create_connection((host, port), timeout=5.0)
            s.settimeout(None)
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return s
        except OSError as exc:
            if time.monotonic() > deadline:
                raise ConnectionError(f"cannot reach the {what} at {host}:{port} ({exc.strerror or exc})") from None
            time.sleep(0.1)


class RicClient:
    """The xApp's E2 side: subscribe, receive indications, delete."""

    def __init__(self, spec: Spec, inbox: queue_mod.Queue, fmt: str, limits=None, secret: bytes | None = None):
        self.spec, self.inbox, self.fmt, self.limits = spec, inbox, fmt, limits
        # one subscription per E2 node (cell k: instance id k + 1)
        self.rids = [(int(spec.xapp_id), k + 1) for k in range(spec.num_cells)]
        self.rid = self.rids[0]
        self.sock = _connect(spec.host, spec.ric_xapp_port, "RIC", spec.start_timeout_s)
        if secret is not None:  # the RIC's admission challenge comes first (live.admission)
            self.sock.settimeout(spec.start_timeout_s)
            try:
                send_frame(self.sock, admission.answer(secret, "xapp", recv_frame(self.sock)))
            except (OSError, ValueError, Closed, FrameError) as exc:
                raise ConnectionError(f"the RIC did not admit this xApp: {exc}") from None
            self.sock.settimeout(None)
        self.control: queue_mod.Queue = queue_mod.Queue()
        self.closed = threading.Event()
        self.received = 0
        threading.Thread(target=self._read, daemon=True, name="ric-reader").start()

    def _send(self, msg: E2Message, cell: int | None = None) -> None:
        pdu = e2ap.encode(msg)
        if cell is not None and self.spec.num_cells > 1:  # addressed to that cell's E2 node
            from .ric import route_to

            pdu = route_to(self.spec.e2_node_id + cell, pdu)
        send_frame(self.sock, pdu)

    def _read(self) -> None:
        for data in frames(self.sock, lambda exc: log(f"E2 connection to the RIC lost: {exc}")):
            try:
                msg = e2ap.decode(data)
            except E2apError as exc:
                log(f"rejected a frame from the RIC: {exc}")
                continue
            if msg.name != "RICindication":
                self.control.put(msg)
                continue
            rx = None
            try:
                if msg.request_id not in self.rids:
                    raise ValueError(f"RIC request id {msg.request_id}, subscribed as "
                                     f"{', '.join(map(str, self.rids))}")
                h = e2sm.decode_header(msg.get("RICindicationHeader"), self.fmt)
                rep = e2sm.decode_report(msg.get("RICindicationMessage"), self.fmt, self.limits)
                rx = time.monotonic_ns()
            except ValueError as exc:  # ReportError is a ValueError
                log(f"rejected RIC INDICATION SN {msg.get('RICindicationSN')}: {exc}")
                continue
            self.received += 1
            plain = msg.get("RICindicationMessage") if self.fmt == "plain" else None
            self.inbox.put(Received("e2", h, rep, rx, plain))
        self.closed.set()
        self.inbox.put(("end", "e2"))

    def subscribe(self) -> None:
        """RIC SUBSCRIPTION for SM-SENS at every E2 node of the run (one report action each)."""
        for k in range(self.spec.num_cells):
            self._subscribe(k)

    def _subscribe(self, cell: int) -> None:
        """One node's RIC SUBSCRIPTION; retried while the RIC does not have that node yet."""
        deadline = time.monotonic() + self.spec.start_timeout_s
        rid = self.rids[cell]
        req = E2Message("RICsubscriptionRequest", {
            "RICrequestID": e2ap.request_id(*rid), "RANfunctionID": e2sm.RAN_FUNCTION_ID,
            "RICsubscriptionDetails": {"ricEventTriggerDefinition": e2sm.event_trigger(1),
                                       "ricAction-ToBeSetup-List": [{"ricActionID": 1, "ricActionType": "report",
                                                                     "ricActionDefinition": e2sm.action_definition(self.fmt)}]}})
        while True:
            self._send(req, cell)
            msg = self._await("RICsubscriptionResponse", "RICsubscriptionFailure", deadline)
            if msg.name == "RICsubscriptionResponse":
                at = f" at E2 node {self.spec.e2_node_id + cell:#x} (cell {cell})" if self.spec.num_cells > 1 else ""
                log(f"subscribed {rid} to RAN function {e2sm.RAN_FUNCTION_ID}{at} (payload {self.fmt})")
                return
            cause = msg.get("Cause")
            if cause != ("ricRequest", "system-not-ready") or time.monotonic() > deadline:
                raise ConnectionError(f"RIC SUBSCRIPTION FAILURE: cause {cause[0]}/{cause[1]}")
            time.sleep(0.1)

    def _await(self, ok: str, bad: str, deadline: float) -> E2Message:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {ok} from the RIC")
            try:
                msg = self.control.get(timeout=min(left, 0.2))
            except queue_mod.Empty:
                if self.closed.is_set():
                    raise ConnectionError("the RIC closed the connection") from None
                continue
            if msg.name in (ok, bad):
                return msg
            log(f"ignored an unexpected {msg.name} from the RIC")

    def delete(self, timeout_s: float = 5.0) -> bool:
        """RIC SUBSCRIPTION DELETE of every node's subscription; True when all were confirmed."""
        return all([self._delete(k, timeout_s) for k in range(self.spec.num_cells)])

    def _delete(self, cell: int, timeout_s: float) -> bool:
        rid = self.rids[cell]
        try:
            self._send(E2Message("RICsubscriptionDeleteRequest", {"RICrequestID": e2ap.request_id(*rid),
                                                                  "RANfunctionID": e2sm.RAN_FUNCTION_ID}), cell)
            msg = self._await("RICsubscriptionDeleteResponse", "RICsubscriptionDeleteFailure",
                              time.monotonic() + timeout_s)
        except (OSError, TimeoutError, ConnectionError) as exc:
            log(f"RIC SUBSCRIPTION DELETE not confirmed: {exc}")
            return False
        ok = msg.name == "RICsubscriptionDeleteResponse"
        log(f"subscription {rid} deleted" if ok else f"RIC SUBSCRIPTION DELETE FAILURE: {msg.get('Cause')}")
        return ok

    def close(self) -> None:
        close_socket(self.sock)


class QueueClient:
    def __init__(self, spec: Spec, inbox: queue_mod.Queue, limits=None):
        self.inbox, self.limits = inbox, limits
        self.sock = _connect(spec.host, spec.gnb_queue_port, "gNB queue", spec.start_timeout_s)
        self.received = 0
        threading.Thread(target=self._read, daemon=True, name="queue-reader").start()

    def _read(self) -> None:
        n = e2sm.PLAIN_HEADER.size
        for data in frames(self.sock, lambda exc: log(f"queue connection to the gNB lost: {exc}")):
            try:
                h = e2sm.decode_header(data[:n], "plain")
                rep = e2sm.decode_report(data[n:], "plain", self.limits)
                rx = time.monotonic_ns()
            except ValueError as exc:
                log(f"rejected a queue frame: {exc}")
                continue
            self.received += 1
            self.inbox.put(Received("queue", h, rep, rx, bytes(data[n:])))
        self.inbox.put(("end", "queue"))

    def close(self) -> None:
        close_socket(self.sock)


class LiveTracker:
    """The batch tracker fed per CPI from received reports, publishing to the track store."""

    def __init__(self, cfg, store, num_cpi: int):
        from ..tracking.xapp import make_tracker
        from .store import detection_rows

        self._detection_rows = detection_rows
        geometry = [(g, u, yaw) for (g, u), yaw in zip(cfg.bistatic_pairs, cfg.pair_yaw_rad)]  # every cell's pairs
        # the batch driver reads has_elevation off the detections; a report carries elevation
        # exactly when the gNB array has a vertical aperture (more than one row)
        self.tracker = make_tracker(cfg.tracker, geometry, cfg.gnb.array.num_rows > 1)
        self.store, self.num_cpi = store, num_cpi
        self.rows, self.diag, self.timing = [], [], []
        self.stepped: list[int] = []
        self.sinks: list = []  # C2 outputs (live.c2 sinks): each CPI's rows, after the stage (4) timing

    def step(self, cpi: int, t_s: float, reports: list) -> float:
        """Tracker step + track write of one CPI; returns stage (4) [ms]."""
        t0 = time.perf_counter()
        reps = [r for r in reports if len(r)]  # as the batch driver: pairs without a detection send nothing
        rows = self.tracker.step(int(cpi), float(t_s), reps)
        self.store.put_cpi(int(cpi), float(t_s), rows, int(sum(len(r) for r in reps)),
                           self._detection_rows(cpi, reps))
        ms = (time.perf_counter() - t0) * 1e3
        for sink in list(self.sinks):  # a lost C2 link drops that sink (no reconnection); tracking goes on
            try:
                sink.send_cpi(int(cpi), float(t_s), rows)
            except OSError as exc:
                log(f"C2 sink {sink.url} dropped at CPI {cpi}: {exc.strerror or exc}")
                self.sinks.remove(sink)
        self.rows.extend(rows)
        self.diag.append({"cpi": int(cpi), "t_s": float(t_s), "num_tracks": len(self.tracker.tracks)})
        self.timing.append({"cpi": int(cpi), "ekf_ms": self.tracker.last_step_ms})
        self.stepped.append(int(cpi))
        return ms

    def tables(self) -> dict[str, pd.DataFrame]:
        from ..tracking.types import TRACK_COLUMNS

        return {"tracks": pd.DataFrame(self.rows, columns=TRACK_COLUMNS), "tracker_cpi": pd.DataFrame(self.diag),
                "tracker_timing": pd.DataFrame(self.timing)}


def main(spec: Spec) -> int:
    stop = install_signals()
    ric = qc = store = live = None
    try:
        secret = admission.read_secret(spec.extra)
        camp, cfg = load_run(spec)
        from .store import open_store

        num_cpi = int(cfg.resolved_num_cpi)
        # the receiver's own limits, from the run's configuration (never the sender's header)
        limits = run_limits(float(cfg.sensing.range_gate_m[1]), cfg.numerology().range_rate_nyquist_mps)
        store = open_store(spec.store, spec.store_dir, run_id(camp.name, spec.configuration, spec.seed))
        inbox: queue_mod.Queue = queue_mod.Queue()
        primary = "e2" if spec.uses_e2 else "queue"
        if spec.uses_e2:
            ric = RicClient(spec, inbox, spec.payload, limits, secret)
        if spec.uses_queue:
            qc = QueueClient(spec, inbox, limits)
        if ric is not None:
            ric.subscribe()
        from .c2 import open_sinks

        sinks = open_sinks([*cfg.c2.sinks, *spec.extra.get("c2", [])], cfg.c2, run_id(camp.name, spec.configuration, spec.seed))
        say("ready")
        live = LiveTracker(cfg, store, num_cpi)
        live.sinks = sinks
        latency: list[dict] = []
        seq = CpiSequencer(num_cpi, len(cfg.pair_cells), cfg.pair_cells)  # one stream per cell
        queue_copies: dict[tuple[int, int], bytes] = {}
        e2_copies: dict[tuple[int, int], bytes] = {}
        mismatches = 0
        with_detections = 0  # reports with at least one detection, on the path that feeds the tracker
        open_paths = {"e2"} if spec.uses_e2 else set()
        open_paths |= {"queue"} if spec.uses_queue else set()
        last = num_cpi - 1
        done_primary = False
        last_queue_seen = not (spec.uses_queue and spec.uses_e2)
        drain_deadline = None
        while True:
            if stop.is_set():
                raise Stop()
            if done_primary and (last_queue_seen or time.monotonic() > drain_deadline):
                break
            try:
                item = inbox.get(timeout=0.2)
            except queue_mod.Empty:
                continue
            if isinstance(item, tuple):  # a reader ended
                open_paths.discard(item[1])
                if primary not in open_paths and not done_primary:
                    what = "the RIC" if primary == "e2" else "the gNB queue"
                    raise ConnectionError(f"{what} closed the connection before the last CPI "
                                          f"(stepped {len(live.stepped)} of {num_cpi})")
                if done_primary:
                    break
                continue
            h = item.header
            tx_stage = "tx" if item.path == "e2" else "queue"
            key = (h.cpi, int(item.report.pair))
            tx = {"cpi": h.cpi, "t_s": h.cpi_time_s, "pair": key[1], "stage": tx_stage,
                  "ms": (item.rx_ns - h.gnb_ns) / 1e6, "transport": spec.transport}
            if item.path == "queue":
                queue_copies[key] = item.payload
                if h.cpi == last:
                    last_queue_seen = True
                if primary == "e2":  # the queue copy of a both-transport run: compared, never tracked
                    latency.append(tx)
                    continue
            got = seq.offer(h.cpi, key[1], h.pairs_in_cpi, item)  # each CPI once, in order
            if seq.last_reason is not None:
                log(f"rejected a report of CPI {h.cpi} pair {key[1]} on {item.path}: {seq.last_reason}")
                continue
            latency.append(tx)
            if spec.uses_queue and spec.uses_e2 and item.path == "e2":
                e2_copies[key] = _plain(item.report, item.payload)
            if not h.dropped:
                latency.append({"cpi": h.cpi, "t_s": h.cpi_time_s, "pair": key[1], "stage": "pipe",
                                "ms": float(h.pipeline_ms), "transport": spec.transport})
            with_detections += len(item.report) > 0
            if got is None:
                continue
            if not live.stepped:
                log(f"tracking from CPI {h.cpi}")
            ms = live.step(h.cpi, h.cpi_time_s, [g.report for g in got])
            latency.append({"cpi": h.cpi, "t_s": h.cpi_time_s, "pair": -1, "stage": "ekf", "ms": ms,
                            "transport": spec.transport})
            if h.cpi == last:
                done_primary = True
                t_last = time.monotonic()
                drain_deadline = t_last + 5.0
        if spec.num_slots:  # the later slots' last CPIs are still being measured: write nothing until they end
            period = spec.period_s(float(cfg.numerology().cpi_s))
            hold_until(t_last + (spec.num_slots - spec.slot) * period / spec.num_slots, stop)
            if stop.is_set():
                raise Stop()
        if spec.uses_queue and spec.uses_e2:
            mismatches = sum(1 for k, v in e2_copies.items() if k in queue_copies and queue_copies[k] != v)
            both = sum(1 for k in e2_copies if k in queue_copies)
            log(f"both transports: {both} report(s) arrived on both, {mismatches} differ")
        if ric is not None:
            ric.delete()
        n_e2 = ric.received if ric else 0
        n_q = qc.received if qc else 0
        log(f"done: {len(live.stepped)} CPI(s) tracked; {n_e2} RIC INDICATION(s), {n_q} queue report(s) received")
        if spec.write_artifacts:
            from .gnb import _write_artifacts

            tables = live.tables()
            tables["latency"] = pd.DataFrame(latency, columns=LATENCY_COLUMNS)
            _write_artifacts(Path(spec.run_dir), tables)
        if seq.num_rejected:
            log(f"rejected {seq.num_rejected} report(s): " + "; ".join(f"{n} {w}" for w, n in seq.rejected.items()))
        _write_counts(Path(spec.run_dir), {"indications_received": n_e2, "queue_received": n_q,
                                           "cpis_tracked": len(live.stepped), "both_mismatches": mismatches,
                                           "reports_with_detections": with_detections,
                                           "reports_rejected": seq.num_rejected})
        if mismatches:
            raise ValueError(f"both transports: {mismatches} report(s) differ between E2 and the queue")
        say("done")
        return 0
    except Stop:
        log(f"stopped after {len(live.stepped) if live else 0} CPI(s) tracked")
        return 0
    except Exception as exc:
        return fatal(log, exc)
    finally:
        for x in (ric, qc, store, *(live.sinks if live else [])):
            if x is not None:
                try:
                    x.close()
                except Exception:
                    pass


def _plain(report, payload: bytes | None) -> bytes:
    from ..phy.sm_sens import encode

    return payload if payload is not None else encode(report, report.limits)


def _write_counts(d: Path, counts: dict) -> None:
    import json

    from ..campaign.store import write_text

    write_text(json.dumps(counts, sort_keys=True) + "\n", d / ".xapp_counts.json")
