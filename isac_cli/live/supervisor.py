"""``isac live``: start the plane's processes for one run, watch them, record the run.

Start order (each waits for the previous one's ``ready`` line): RIC relay (its two listening
ports), gNB (E2 SETUP done; its queue port), xApp (subscribed), and the dashboard if asked. A run
with several cells starts one gNB process per cell (``gnb``, ``gnb2``, ``gnb3``), each its own E2
node; the xApp subscribes at every one through the one RIC, and the cells' tables are merged
into the run's as the batch stage merges them. The
gNB starts streaming once its transports have a receiver. The run ends when the xApp has tracked
the last CPI and exited, and the gNB has written its tables; then the gNB and the RIC are stopped
(SIGTERM) and ``run.yaml`` is written last, in the batch layout
(``<out>/runs/<campaign>/<configuration>/seed-<seed>/``) with the batch stage keys and artifact
hashes, plus a ``live`` section (transport, pace, payload, store, delivery counts).

A process that exits on its own before that (a crash, a kill) stops the others: one line says
which, with its exit status and its last message. Ctrl-C stops all of them (SIGTERM, then SIGKILL
after 5 s) and leaves the run unrecorded. The processes write into ``<run>/.live-attempt/``, moved
into the run directory only when every one has ended cleanly, so a re-run that fails or is
interrupted leaves an earlier record of the run as it was (with ``--dashboard``, which keeps
reading the track store after the run, they write in place, and the record is removed first).

Several runs at once (``isac live --parallel N``, :func:`run_parallel`) share the host by time
division: every process of every run starts and reports ready first, then one common epoch starts
all the streams, run k's CPIs ending k T/N after run j's. A run's per-CPI work (the next CPI's
channel emulation, sensing, transport, tracking: tens of ms of the 640 ms period) then runs alone on
the host while it fits in its T/N slot; the record says how long the longest CPI took and how many
overran (``slot_busy_max_ms``, ``slot_overruns``), and where the first CPI actually began.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import queue as queue_mod
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..campaign.store import INCOMPLETE
from . import admission
from .proc import LAUNCHER_PID_VARIABLE, PACES, TRANSPORTS, Spec

ROLE_ORDER = ("ric", "gnb", "xapp", "dashboard")
ATTEMPT = ".live-attempt"  # inside the run directory: where a live run's processes write until it completes
ADMITTED = ("ric", "gnb", "xapp")  # the roles whose processes hold the run secret (live.admission)
READY_TIMEOUT_S = 60.0


class LiveError(Exception):
    """A live run that could not start or did not finish (one line)."""


@dataclass(eq=False)
class Child:
    role: str  # its name among the children: the role, or gnb2, gnb3 for further cells' gNBs
    proc: subprocess.Popen
    lines: queue_mod.Queue = field(default_factory=queue_mod.Queue)
    last_err: str = ""
    done: bool = False
    armed: bool = False  # a slotted gNB waiting for its go line
    stopping: bool = False
    summary: dict = field(default_factory=dict)

    @property
    def pid(self) -> int:
        return self.proc.pid


def _status(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with status {code}"


class Supervisor:
    def __init__(self, err=None):
        self.children: dict[str, Child] = {}
        self.secret = admission.new_secret()  # this run's; reaches each child through a pipe only
        lock = threading.Lock()  # one relay thread per process: whole lines, never interleaved

        def emit(m: str) -> None:
            with lock:
                (err or (lambda x: print(x, file=sys.stderr, flush=True)))(m)

        self.err = emit

    def start(self, role: str, spec: Spec, pass_fds: tuple[int, ...] = (), name: str | None = None,
              stdin: bool = False) -> Child:
        """Start one process of ``role``, known as ``name`` (default: the role); ``stdin``: a pipe
        the launcher writes to (:meth:`send`), else none."""
        # the child watches this pid, not its parent at the time it gets there: a launcher that dies
        # during the child's imports would otherwise be recorded as pid 1 and never missed
        env = dict(os.environ, PYTHONUNBUFFERED="1", **{LAUNCHER_PID_VARIABLE: str(os.getpid())})
        secret_fds: tuple[int, ...] = ()
        if role in ADMITTED:
            secret_fds = (admission.hand_over(self.secret),)
            spec = replace(spec, extra={**spec.extra, "secret_fd": secret_fds[0]})
        try:
            p = subprocess.Popen([sys.executable, "-m", "isac_cli.live.node", role, spec.to_json()],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.PIPE if stdin else subprocess.DEVNULL, text=True,
                                 bufsize=1, env=env, pass_fds=(*pass_fds, *secret_fds))
        finally:
            for fd in secret_fds:
                os.close(fd)  # the child holds its own copy
        ch = Child(name or role, p)
        self.children[ch.role] = ch

        def out():
            for line in p.stdout:
                ch.lines.put(line.strip())
            ch.lines.put(None)

        def err():
            for line in p.stderr:
                line = line.rstrip("\n")
                if line:
                    ch.last_err = line
                    self.err(line)

        threading.Thread(target=out, daemon=True).start()
        threading.Thread(target=err, daemon=True).start()
        return ch

    def wait_ready(self, ch: Child, timeout_s: float = READY_TIMEOUT_S) -> dict[str, str]:
        deadline = time.monotonic() + timeout_s
        while True:
            self.check()
            try:
                line = ch.lines.get(timeout=0.05)
            except queue_mod.Empty:
                if time.monotonic() > deadline:
                    raise LiveError(f"{ch.role} (pid {ch.pid}) not ready within {timeout_s:g} s")
                continue
            if line is None:
                time.sleep(0.2)  # its exit status is about to show
                self.check()
                raise LiveError(f"{ch.role} (pid {ch.pid}) closed its output before it was ready")
            if line.startswith("ready"):
                return dict(kv.split("=", 1) for kv in line.split()[1:])

    def poll_lines(self) -> None:
        for ch in self.children.values():
            while True:
                try:
                    line = ch.lines.get_nowait()
                except queue_mod.Empty:
                    break
                if line is not None and line.split()[:1] == ["done"]:
                    ch.done = True
                    ch.summary = dict(kv.split("=", 1) for kv in line.split()[1:])
                elif line == "armed":
                    ch.armed = True

    def send(self, name: str, line: str) -> None:
        """One line to the stdin of the process ``name`` (started with ``stdin=True``)."""
        ch = self.children[name]
        try:
            ch.proc.stdin.write(line + "\n")
            ch.proc.stdin.flush()
        except OSError:  # it has ended: check() reports how, with its own last line
            pass

    def check(self) -> None:
        """Raise :class:`LiveError` naming the first process that ended on its own badly."""
        for ch in self.children.values():
            code = ch.proc.poll()
            if code is None or ch.stopping:
                continue
            if ch.role == "xapp" and code == 0 and ch.done:
                continue
            time.sleep(0.1)  # let its last stderr line arrive
            if ch.role == "xapp" and code == 0:  # its done line may still have been in the pipe
                self.poll_lines()
                if ch.done:
                    continue
            # its own one-line error, if it wrote one (a killed process writes none)
            why = f": {ch.last_err}" if f"{ch.role}: error:" in ch.last_err else ""
            others = [r for r, c in self.children.items() if c is not ch and c.proc.poll() is None]
            raise LiveError(f"{ch.role} (pid {ch.pid}) {_status(code)}{why}"
                            + (f"; stopping {', '.join(others)}" if others else ""))

    def stop(self, roles=None, grace_s: float = 5.0) -> dict[str, int]:
        chs = [self.children[r] for r in (roles or list(self.children)) if r in self.children]
        for ch in chs:
            ch.stopping = True
            if ch.proc.poll() is None:
                try:
                    ch.proc.send_signal(signal.SIGTERM)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + grace_s
        codes = {}
        for ch in chs:
            try:
                codes[ch.role] = ch.proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                ch.proc.kill()
                codes[ch.role] = ch.proc.wait()
        return codes


def _run_dir(out: Path, campaign: str, configuration: str, seed: int) -> Path:
    from ..campaign.store import run_dir

    return run_dir(out, campaign, configuration, seed)


#: the longest --pace period [s] (an hour per CPI; beyond it a run is stalled, not paced)
MAX_PACE_S = 3600.0


def check_options(transport: str, pace: str, payload: str, store: str) -> None:
    from .e2sm import FORMATS
    from .store import check_url

    if transport not in TRANSPORTS:
        raise LiveError(f"--transport {transport!r}: expected one of auto, {', '.join(TRANSPORTS)}")
    if pace not in PACES:
        try:
            if not 0 <= float(pace) <= MAX_PACE_S:  # nan and inf fail too
                raise ValueError
        except ValueError:
            raise LiveError(f"--pace {pace!r}: expected radio, max or a period in seconds in [0, {MAX_PACE_S:g}]") from None
    if payload not in FORMATS:
        raise LiveError(f"--payload {payload!r}: expected one of {', '.join(FORMATS)}")
    try:
        check_url(store)
    except Exception as exc:
        raise LiveError(str(exc)) from None


def parse_listen(addr: str) -> tuple[str, int]:
    host, sep, port = addr.rpartition(":")
    if not sep or not host or not (port.isascii() and port.isdigit()) or not 0 <= int(port) < 65536:
        raise LiveError(f"--dashboard {addr!r}: expected HOST:PORT, e.g. 127.0.0.1:8000")
    return host, int(port)


class LiveRun:
    """One (configuration, seed) of a campaign run live, in steps a launcher can interleave with
    other runs' (:func:`run_parallel`): :meth:`spawn` (lock, clean, start the processes),
    :meth:`wait_up` (every ``ready`` line), :meth:`go` (slotted runs: the common epoch),
    :meth:`poll` until it returns True, :meth:`finish` (stop, count, record); :meth:`close`
    always. ``slot``/``num_slots``: its share of the CPI period (:attr:`~.proc.Spec.num_slots`)."""

    def __init__(self, camp, configuration: str, seed: int, out: Path, transport: str = "e2", pace: str = "radio",
                 payload: str = "plain", store: str = "sqlite", dashboard: str | None = None, info=None,
                 c2: list[str] | None = None, slot: int = 0, num_slots: int = 0):
        self.info = info or (lambda m: print(m, file=sys.stderr, flush=True))
        check_options(transport, pace, payload, store)
        self.camp, self.configuration, self.seed, self.out = camp, configuration, int(seed), out
        self.transport, self.pace, self.payload, self.store, self.c2 = transport, pace, payload, store, c2
        self.listen = parse_listen(dashboard) if dashboard else None
        self.run_dir = _run_dir(out, camp.name, configuration, seed)
        # the processes write into an attempt folder, moved into the run directory only once they
        # have all ended cleanly: a re-run that fails or is interrupted leaves a complete run whole.
        # With a dashboard (it keeps reading the track store after the run) they write in place.
        self.work_dir = self.run_dir if dashboard else self.run_dir / ATTEMPT
        from ..campaign.store import run_id as _run_id

        self.run_id = _run_id(camp.name, configuration, seed)
        self.num_cells = len(camp.configs[configuration].cell_list)
        if self.num_cells > 1 and transport != "e2":
            raise LiveError(f"--transport {transport}: a run with {self.num_cells} cells streams over E2 only (one E2 "
                            "node per cell); the direct queue serves one gNB")
        self.slot, self.num_slots = int(slot), int(num_slots)
        self.spec = Spec.for_run(camp, configuration, seed, self.work_dir, transport=transport, pace=pace,
                                 payload=payload, store=store, num_cells=self.num_cells, slot=self.slot,
                                 num_slots=self.num_slots, track_store_dir=str(self.run_dir.resolve()))
        self.gnbs = gnb_names(self.num_cells)
        # concurrent runs' process lines interleave: each carries its run's name
        tag = f"[{configuration}/seed-{self.seed}] "
        self.sup = Supervisor(err=(lambda m: self.info(tag + m)) if num_slots else None)
        self.url = None
        self._stack = contextlib.ExitStack()

    @property
    def period_ms(self) -> float:
        """The stream's CPI period [ms]."""
        return self.spec.period_s(float(self.camp.configs[self.configuration].numerology().cpi_s)) * 1e3

    def spawn(self) -> None:
        """Take the run's lock, remove what a previous attempt left, start every process."""
        def waiting():
            self.info(f"run {self.run_id}: being computed by another process; waiting")

        run_dir, store, spec, sup = self.work_dir, self.store, self.spec, self.sup
        self._stack.enter_context(file_lock(self.run_dir / ".lock", on_wait=waiting))
        if store != "sqlite":  # an unreachable store fails here, before a complete run is touched
            _reset_store(store, run_dir, self.run_id)
        if run_dir == self.run_dir:  # in place: incomplete until rewritten
            (run_dir / "run.yaml").unlink(missing_ok=True)
        else:
            shutil.rmtree(run_dir, ignore_errors=True)  # what an earlier attempt left
            run_dir.mkdir(parents=True)
        for p in [run_dir / "latency.parquet", run_dir / ".xapp_counts.json"]:
            p.unlink(missing_ok=True)
        shutil.rmtree(run_dir / ".cells", ignore_errors=True)
        if store == "sqlite":  # the live view, beside the record: reset for this attempt
            self._remove_track_store()
        self.t0 = time.perf_counter()
        # the listening sockets are bound here and handed to their processes, so all of them
        # start at once and every port is known before anyone connects
        socks = {"e2": socket.create_server((spec.host, 0)), "xapp": socket.create_server((spec.host, 0))}
        if spec.uses_queue:
            socks["queue"] = socket.create_server((spec.host, 0))
        ports = {k: s.getsockname()[1] for k, s in socks.items()}
        spec = self.spec = replace(spec, ric_e2_port=ports["e2"], ric_xapp_port=ports["xapp"],
                                   gnb_queue_port=ports.get("queue", 0))
        fds = {k: s.fileno() for k, s in socks.items()}
        go = self.num_slots > 0  # the gNBs read their go line on stdin
        try:
            sup.start("ric", replace(spec, extra={"fds": {"e2": fds["e2"], "xapp": fds["xapp"]}}),
                      (fds["e2"], fds["xapp"]))
            rd = {"rdmaps": True} if self.listen else {}  # heat-maps for the operator display
            sup.start("gnb", replace(spec, extra={**rd, **({"fds": {"queue": fds["queue"]}} if "queue" in fds else {})}),
                      (fds["queue"],) if "queue" in fds else (), stdin=go)
            for k, name in enumerate(self.gnbs[1:], start=1):  # further cells: E2 only
                sup.start("gnb", replace(spec, cell=k, extra=rd), name=name, stdin=go)
            sup.start("xapp", replace(spec, extra={**spec.extra, "c2": list(self.c2)}) if self.c2 else spec)  # --c2 sinks
            if self.listen:
                dspec = replace(spec, extra={"listen": f"{self.listen[0]}:{self.listen[1]}", "live": True})
                sup.start("dashboard", dspec)
        finally:
            for s in socks.values():
                s.close()

    def wait_up(self) -> None:
        """Every process's ``ready`` line (the dashboard's URL said)."""
        sup = self.sup
        for role in ("ric", *self.gnbs, "xapp", "dashboard"):
            if role in sup.children:
                ready = sup.wait_ready(sup.children[role])
                if role == "dashboard":
                    self.url = ready.get("url")
                    self.info(f"live: dashboard at {self.url}")
        self.info(f"live: {self.run_id}: RIC, " + (f"{self.num_cells} gNBs (one E2 node per cell)" if self.num_cells > 1
                                                  else "gNB")
                  + f" and xApp up (transport {self.transport}, pace {self.pace}, payload {self.payload}, "
                  f"store {self.store})" + (f", slot {self.slot + 1} of {self.num_slots}" if self.num_slots else ""))

    @property
    def armed(self) -> bool:
        """Every gNB waits for its go (slotted runs): its receivers are up."""
        self.sup.check()
        self.sup.poll_lines()
        return all(self.sup.children[g].armed for g in self.gnbs)

    def go(self, epoch_ns: int) -> None:
        """Start the slotted stream: CPI c ends at ``epoch_ns`` + slot + (c + 1) periods."""
        self.epoch_ns = int(epoch_ns)
        for g in self.gnbs:
            self.sup.send(g, f"go {self.epoch_ns}")

    def poll(self) -> bool:
        """True once the xApp has tracked the stream and exited and every gNB is done."""
        sup = self.sup
        sup.check()
        sup.poll_lines()
        x = sup.children["xapp"]
        return x.done and all(sup.children[g].done for g in self.gnbs) and x.proc.poll() is not None

    def finish(self) -> Path:
        """Stop the gNBs and the RIC, count, check the slot, write the record; the run directory."""
        sup, camp, configuration, run_dir = self.sup, self.camp, self.configuration, self.work_dir
        codes = sup.stop([*self.gnbs, "ric"])
        bad = {r: c for r, c in codes.items() if c != 0}
        if bad:
            raise LiveError("; ".join(f"{r} (pid {sup.children[r].pid}) {_status(c)} when stopped"
                                      for r, c in bad.items()))
        counts = _read_counts(run_dir)
        first_ns = sup.children["gnb"].summary.pop("first_ns", None)  # cell 0's first CPI on the host clock
        for g in self.gnbs:  # summed over the cells' gNBs
            sup.children[g].summary.pop("first_ns", None)
            for k, v in sup.children[g].summary.items():
                counts[f"gnb_{k}"] = counts.get(f"gnb_{k}", 0) + int(v)
        if self.num_cells > 1:
            counts["e2_nodes"] = self.num_cells
            _merge_cells(run_dir, self.num_cells)
        num_cpi = int(camp.configs[configuration].resolved_num_cpi)
        # complete only when every CPI the gNB sent was tracked and nothing else arrived
        why = [] if counts.get("cpis_tracked") == num_cpi else \
            [f"{counts.get('cpis_tracked')} of the {num_cpi} CPIs the gNB sent were tracked"]
        if counts.get("reports_rejected"):  # something not of the gNB's stream reached the xApp
            why.append(f"{counts['reports_rejected']} report(s) out of sequence rejected")
        live_rec = {"transport": self.transport, "pace": self.pace, "payload": self.payload, "store": self.store,
                    "framing": "TCP loopback, 4-byte length prefix (no SCTP on this host)", **counts,
                    "wall_s": round(time.perf_counter() - self.t0, 3)}
        if self.num_slots:
            slot_ms = self.period_ms / self.num_slots
            busy = slot_busy_ms(run_dir)
            over = [int(c) for c, b in busy.items() if b > slot_ms]
            live_rec.update({"slot": self.slot, "num_slots": self.num_slots, "slot_ms": round(slot_ms, 3),
                             # when CPI 0's sensing began after the common epoch: one period plus the slot's offset
                             "first_cpi_after_epoch_ms": (round((int(first_ns) - self.epoch_ns) / 1e6, 3)
                                                          if first_ns is not None else None),
                             "slot_busy_max_ms": round(float(max(busy.values(), default=0.0)), 3),
                             "slot_overruns": len(over)})
            if over:
                self.info(f"live: warning: {self.run_id}: {len(over)} of {len(busy)} CPI(s) kept the host busy "
                          f"longer than the {slot_ms:.0f} ms slot (longest {max(busy.values()):.0f} ms, CPI "
                          f"{max(busy, key=busy.get)}): the parallel streams may have overlapped there")
        if why:
            live_rec[INCOMPLETE] = "; ".join(why)
        if run_dir != self.run_dir:  # every process ended cleanly: the attempt becomes the run
            (self.run_dir / "run.yaml").unlink(missing_ok=True)
            for f in sorted(run_dir.iterdir()):
                os.replace(f, self.run_dir / f.name)
            run_dir.rmdir()
            run_dir = self.run_dir
        _write_record(camp, configuration, self.seed, run_dir, live_rec)
        if why:
            raise LiveError(f"{self.run_id} incomplete ({live_rec[INCOMPLETE]}); its record says so and "
                            "`isac run` recomputes it")
        self.info(f"live: {self.run_id} complete in {time.perf_counter() - self.t0:.1f} s: "
                  f"{counts.get('cpis_tracked')} CPI(s) tracked, {counts.get('indications_received')} RIC "
                  f"INDICATION(s) and {counts.get('queue_received')} queue report(s) received; artifacts in {run_dir}")
        return run_dir

    def hold_dashboard(self) -> None:
        """Keep the dashboard serving after the run until Ctrl-C."""
        self.info(f"live: dashboard still serving at {self.url}; Ctrl-C to stop it")
        try:
            while True:
                self.sup.check()
                time.sleep(0.2)
        except KeyboardInterrupt:
            self.info("live: dashboard stopped")

    def interrupted(self) -> None:
        running = [r for r, c in self.sup.children.items() if c.proc.poll() is None]
        self.sup.stop()
        self.info(f"interrupted: stopped {', '.join(running) or 'nothing (all had ended)'}; run {self.run_id} "
                  + self.left_as)

    @property
    def left_as(self) -> str:
        """What a run that did not complete this time is left as."""
        if self.work_dir != self.run_dir and (self.run_dir / "run.yaml").exists():
            return "not recorded (its earlier record stands)"
        return "left incomplete (no run.yaml)"

    def _remove_track_store(self) -> None:
        for suffix in ("", "-wal", "-shm"):
            (self.run_dir / f"live.sqlite{suffix}").unlink(missing_ok=True)

    def close(self) -> None:
        """Stop whatever still runs, remove an attempt that did not become the run (and its track
        store: playback of the run then reads its recorded artifacts), release the lock."""
        try:
            self.sup.stop()
            if self.work_dir != self.run_dir and self.work_dir.exists():
                shutil.rmtree(self.work_dir, ignore_errors=True)
                if self.store == "sqlite":
                    self._remove_track_store()
        finally:
            self._stack.close()


def run_live(camp, configuration: str, seed: int, out: Path, transport: str = "e2", pace: str = "radio",
             payload: str = "plain", store: str = "sqlite", dashboard: str | None = None, info=None,
             keep_dashboard: bool = True, c2: list[str] | None = None) -> Path:
    """Run one (configuration, seed) of ``camp`` live; returns the run directory.

    Raises :class:`LiveError` (one line) when a process fails; KeyboardInterrupt after stopping
    every process (the run is then incomplete).
    """
    run = LiveRun(camp, configuration, seed, out, transport, pace, payload, store, dashboard, info, c2)
    try:
        run.spawn()
        run.wait_up()
        while not run.poll():
            time.sleep(0.05)
        run_dir = run.finish()
        if run.listen and keep_dashboard:
            run.hold_dashboard()
        return run_dir
    except KeyboardInterrupt:
        run.interrupted()
        raise
    finally:
        run.close()


#: the launcher's lead between the last gNB armed and the common epoch [s] (the go lines' delivery)
GO_LEAD_S = 0.2


def run_parallel(runs: list[LiveRun]) -> list[Path]:
    """Run ``runs`` at once, each in its slot of the CPI period (``LiveRun(..., slot=k,
    num_slots=len(runs))``): every process of every run is started and up, and every gNB's
    receivers are, before the common epoch, so no run's start-up lands in another's stream; from
    then on run k's CPI c ends at epoch + k T/N + (c + 1) T. While each run's per-CPI work (channel
    emulation of the next CPI, sensing, transport, tracking) fits in T/N, the streams never share
    the host; a run whose work did not is warned about and counted in its record
    (``slot_overruns``). Returns the run directories; on a failure or Ctrl-C every run is stopped."""
    check_group(runs)
    state = {r.run_id: "waiting" for r in runs}  # waiting -> spawned -> complete
    try:
        for r in runs:
            r.spawn()
            state[r.run_id] = "spawned"
        for r in runs:
            r.wait_up()
        deadline = time.monotonic() + max(r.spec.start_timeout_s for r in runs)
        while not all(_named(r, lambda: r.armed) for r in runs):
            if time.monotonic() > deadline:
                raise LiveError("not every gNB had its receivers within the start timeout: "
                                + ", ".join(r.run_id for r in runs if not r.armed))
            time.sleep(0.01)
        epoch = time.monotonic_ns() + int(GO_LEAD_S * 1e9)
        for r in runs:
            r.go(epoch)
        pending = list(runs)
        out = {}
        while pending:
            for r in [r for r in pending if _named(r, r.poll)]:
                out[r.run_id] = _named(r, r.finish)
                state[r.run_id] = "complete"
                pending.remove(r)
            time.sleep(0.02)
        return [out[r.run_id] for r in runs]
    except KeyboardInterrupt:
        for r in runs:
            if state[r.run_id] == "spawned":
                r.interrupted()
        raise
    except LiveError as exc:
        left = [r for r in runs if state[r.run_id] == "spawned" and r is not getattr(exc, "run", None)]
        for r in left:
            r.sup.stop()
        if left:
            runs[0].info("live: stopped the group's other runs: " + ", ".join(f"{r.run_id} {r.left_as}" for r in left))
        raise
    finally:
        for r in runs:
            r.close()


def _named(run: LiveRun, step):
    """``step()``, its :class:`LiveError` prefixed with the run's name (several run at once)."""
    try:
        return step()
    except LiveError as exc:
        named = LiveError(f"{run.run_id}: {exc}")
        named.run = run
        raise named from None


def check_group(runs: list[LiveRun]) -> None:
    """One :class:`LiveError` line unless ``runs`` can share a CPI period: one positive period for
    all, and no single-file track store shared between them."""
    periods = {r.period_ms for r in runs}
    if len(periods) > 1:
        raise LiveError("--parallel: the runs' CPI periods differ (" + ", ".join(f"{r.run_id} {r.period_ms:g} ms"
                                                                            for r in runs) + "); one period is shared")
    if periods == {0.0}:
        raise LiveError(f"--parallel needs a paced stream (--pace radio or a period > 0): at --pace "
                        f"{runs[0].pace} there is no period to share")
    if len(runs) > 1 and runs[0].store.startswith("sqlite:///"):
        raise LiveError(f"--store {runs[0].store}: one SQLite file holds one run's tracks; --parallel runs "
                        "need each its own (the default sqlite, in each run directory) or redis://")


def slot_busy_ms(run_dir: Path) -> dict[int, float]:
    """Per CPI c, how long the run kept the host busy in its slot [ms]: the measured stages of CPI
    c (``latency.parquet``: sensing, transport, tracking, every pair) plus the gNB's emulation of
    CPI c + 1's channel (``timing.parquet``), which follows them before the next period's wait."""
    import pandas as pd

    lat = pd.read_parquet(Path(run_dir) / "latency.parquet", columns=["cpi", "ms"])
    tim = pd.read_parquet(Path(run_dir) / "timing.parquet", columns=["cpi", "channel_ms"])
    busy = lat.groupby("cpi").ms.sum()
    chan = tim.groupby("cpi").channel_ms.max()  # one emulation per CPI, recorded on each pair's row
    nxt = chan.rename(index=lambda c: c - 1).reindex(busy.index, fill_value=0.0)
    return {int(c): float(v) for c, v in (busy + nxt).items()}


def gnb_names(num_cells: int) -> list[str]:
    """The gNB processes' names: ``gnb`` for cell 0, ``gnb2``, ``gnb3`` for the further cells."""
    return ["gnb"] + [f"gnb{k + 1}" for k in range(1, num_cells)]


def _merge_cells(run_dir: Path, num_cells: int) -> None:
    """The run's sensing tables from the cells' gNB processes (``.cells/<k>/``), merged as the batch
    stage merges its per-cell sources; the per-cell copies are then removed."""
    import pandas as pd

    from ..campaign.stages import STAGES, merge_cell_tables
    from ..campaign.store import write_parquet
    from .gnb import cell_dir

    names = [n for n in STAGES[1].outputs]
    per_cell = []
    for k in range(num_cells):
        d = cell_dir(run_dir, k)
        missing = [n for n in names if not (d / f"{n}.parquet").exists()]
        if missing:
            raise LiveError(f"{d}: the gNB of cell {k} left no {', '.join(missing)} table(s)")
        per_cell.append({n: pd.read_parquet(d / f"{n}.parquet") for n in names})
    for n, df in merge_cell_tables(per_cell).items():
        write_parquet(df, Path(run_dir) / f"{n}.parquet")
    shutil.rmtree(Path(run_dir) / ".cells", ignore_errors=True)


def probe_store(url: str) -> None:
    """One-line :class:`LiveError` naming ``--store`` unless its store opens (a Redis server that
    answers, a SQLite file that can be created or opened); run before any run directory is made.
    The in-run-directory ``sqlite`` default is always openable where the run can be written."""
    from .store import StoreError, open_store

    if url == "sqlite":
        return
    try:
        open_store(url, Path("."), "probe").close()
    except StoreError as exc:
        msg = str(exc)
        raise LiveError(f"--store {url}: {msg[len(url) + 2:] if msg.startswith(url + ': ') else msg}") from None


def _reset_store(url: str, run_dir: Path, run_id: str) -> None:
    from .store import StoreError, open_store

    try:
        s = open_store(url, run_dir, run_id)
    except StoreError as exc:
        raise LiveError(str(exc)) from None
    s.reset()
    s.close()


def _read_counts(run_dir: Path) -> dict:
    p = run_dir / ".xapp_counts.json"
    try:
        counts = json.loads(p.read_text())
    except (OSError, ValueError):
        return {}
    p.unlink(missing_ok=True)
    return counts


def _write_record(camp, configuration: str, seed: int, run_dir: Path, live: dict) -> None:
    """The run's family nodes and ``run.yaml``, by the batch executor's own functions
    (:func:`~isac_cli.campaign.executor.compute_families`, :func:`~isac_cli.campaign.executor.write_run`)
    on the tables the processes wrote, plus ``driver: live`` and the ``live`` section. The
    wall-clock ``latency`` table is not hashed in the record; a family that reads it is keyed on
    its sha256."""
    from ..campaign.executor import RunJob, compute_families, write_run
    from ..campaign.stages import STAGES, family_nodes, stage_keys
    from ..campaign.store import StageCache, bytes_hash, cache_root

    cfg = camp.configs[configuration]
    job = RunJob(camp.name, configuration, int(seed), cfg, camp.scene, Path(run_dir).parents[3])
    if job.run_dir.resolve() != Path(run_dir).resolve():
        raise LiveError(f"{run_dir}: not the store's directory of run {job.run_id}")
    blobs = {}
    for name in [n for st in STAGES for n in st.outputs] + ["latency"]:
        p = Path(run_dir) / f"{name}.parquet"
        if not p.exists():
            raise LiveError(f"{p}: missing after the live run")
        blobs[name] = p.read_bytes()
    keys = stage_keys(cfg, camp.scene, seed)
    read = {a for node in family_nodes(cfg) for a in node.family.reads}
    inputs = {"latency": bytes_hash(blobs["latency"])} if "latency" in read else {}
    compute_families(job, keys, blobs, StageCache(cache_root(job.out_root)), artifact_hashes=inputs)
    write_run(job, keys, blobs, extra={"driver": "live", "live": live}, unhashed=frozenset({"latency"}),
              input_hashes=inputs)


def file_lock(path: Path, on_wait=None):
    """The store's inter-process run lock (the one ``isac run`` takes on the same run)."""
    from ..campaign.store import file_lock as store_lock

    return store_lock(path, on_wait=on_wait)
