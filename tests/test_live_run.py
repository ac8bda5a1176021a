"""The live plane as real processes on loopback sockets (isac live; ric / gnb / xapp processes).

No test asserts a duration: timing figures come from the latency campaign. Runs use --pace max,
or a short fixed period where a test must act mid-run.
"""

import dataclasses
import json
import os
import queue
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytest.importorskip("asn1tools", reason="the live extra (asn1tools) is not installed")
pytest.importorskip("pycrate_asn1dir", reason="the live extra (pycrate) is not installed")

from isac_cli.campaign.executor import execute, plan  # noqa: E402
from isac_cli.campaign.manifest import load_campaign  # noqa: E402
from isac_cli.live import admission, e2ap  # noqa: E402
from isac_cli.live.framing import frame  # noqa: E402
from isac_cli.live.proc import Spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
ISAC = [sys.executable, "-m", "isac_cli.cli"]
HASHED = ["truth", "detections", "cpi", "margins", "rd_snapshot", "tracks", "tracker_cpi"]


def _isac(*args, timeout=120, **kw):
    return subprocess.run([*ISAC, *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw)


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    out = tmp_path_factory.mktemp("batch")
    job = plan(load_campaign(SMOKE), out)[0]
    assert execute(job) == "done"
    return job.run_dir


@pytest.fixture(scope="module")
def live_e2(tmp_path_factory):
    out = tmp_path_factory.mktemp("live_e2")
    r = _isac("live", SMOKE, "--pace", "max", "--transport", "e2", "--out", out)
    assert r.returncode == 0, r.stderr
    return out / "runs" / "smoke" / "baseline" / "seed-7", r


def _record(d: Path) -> dict:
    return yaml.safe_load((d / "run.yaml").read_text())


def test_live_equals_batch(batch, live_e2):
    d, _ = live_e2
    a, b = _record(batch), _record(d)
    assert b["driver"] == "live" and b["stage_keys"] == a["stage_keys"]
    # the one-time start-up ran before the first CPI (recorded apart from the latency samples) and
    # changed nothing the run records (the byte-identity below)
    assert isinstance(b["live"]["gnb_startup_ms"], int) and b["live"]["gnb_startup_ms"] >= 0
    # every hashed artifact is byte-identical: truth, detections, per-CPI rows and the tracks
    assert {k: b["artifacts"][k] for k in HASHED} == {k: a["artifacts"][k] for k in HASHED}
    pd.testing.assert_frame_equal(pd.read_parquet(d / "tracks.parquet"), pd.read_parquet(batch / "tracks.parquet"))
    assert len(pd.read_parquet(d / "tracks.parquet")) > 0  # the smoke transit is tracked at all
    # the batch executor accepts the live run as this run, complete and verified
    job = plan(load_campaign(SMOKE), d.parents[3])[0]
    assert execute(job) == "skipped"


def test_one_for_one_delivery_with_the_queue_off(batch, live_e2):
    d, _ = live_e2
    live = _record(d)["live"]
    det = pd.read_parquet(d / "detections.parquet")
    num_cpi = pd.read_parquet(d / "cpi.parquet").cpi.nunique()
    assert live["queue_received"] == 0 and live["gnb_sent_queue"] == 0
    # every RIC INDICATION the gNB sent arrived, one per CPI (one pair), and those carrying
    # detections are exactly the CPIs the gNB detected in
    assert live["gnb_sent_e2"] == live["indications_received"] == num_cpi == 3
    assert live["reports_with_detections"] == det.cpi.nunique()
    lat = pd.read_parquet(d / "latency.parquet")
    assert sorted(lat[lat.stage == "tx"].cpi) == [0, 1, 2] and (lat.stage == "queue").sum() == 0


def test_lost_cpis_reach_the_tracker_as_empty_reports(tmp_path):
    # whole-CPI dropouts: the gNB sends an empty report flagged dropped, the xApp steps through it
    m = tmp_path / "drops.yaml"
    m.write_text(f"campaign: drops\nextends: {SMOKE}\nnum_cpi: 8\nimpairments: {{cpi_drop_probability: 0.4}}\n"
                 "configurations: {baseline: {}}\n")
    job = plan(load_campaign(m), tmp_path / "batch")[0]
    execute(job)
    r = _isac("live", m, "--pace", "max", "--out", tmp_path / "live")
    assert r.returncode == 0, r.stderr
    d = tmp_path / "live" / "runs" / "drops" / "baseline" / "seed-7"
    cpi = pd.read_parquet(d / "cpi.parquet")
    assert 0 < cpi.dropped.sum() < 8  # the seed drops some CPIs, not all
    a, b = _record(job.run_dir), _record(d)
    assert {k: b["artifacts"][k] for k in HASHED} == {k: a["artifacts"][k] for k in HASHED}
    live = b["live"]
    assert live["gnb_sent_e2"] == live["indications_received"] == live["cpis_tracked"] == 8
    assert live["reports_with_detections"] == pd.read_parquet(d / "detections.parquet").cpi.nunique()


def test_latency_table(live_e2):
    d, _ = live_e2
    lat = pd.read_parquet(d / "latency.parquet")
    assert list(lat.columns) == ["cpi", "t_s", "pair", "stage", "ms", "transport"]
    counts = lat.groupby("stage").size().to_dict()
    assert counts == {"pipe": 3, "tx": 3, "ekf": 3}
    assert (lat.ms > 0).all() and set(lat.transport) == {"e2"}
    # the pipeline stage the header carried is the gNB's own timing of the same CPIs
    timing = pd.read_parquet(d / "timing.parquet")
    pipe = lat[lat.stage == "pipe"].sort_values("cpi").ms.to_numpy()
    assert pipe == pytest.approx(timing.sort_values("cpi").sensing_ms.to_numpy(), rel=1e-6)


@pytest.fixture(scope="module")
def redis_url(tmp_path_factory):
    exe = shutil.which("redis-server")
    if exe is None:
        yield None
        return
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    d = tmp_path_factory.mktemp("redis")
    p = subprocess.Popen([exe, "--port", str(port), "--bind", "127.0.0.1", "--save", "", "--appendonly", "no",
                          "--dir", str(d)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    import redis

    r = redis.Redis(port=port)
    for _ in range(100):
        try:
            r.ping()
            break
        except redis.ConnectionError:
            time.sleep(0.05)
    yield f"redis://127.0.0.1:{port}/0"
    p.terminate()
    p.wait(10)


def test_both_transports_asn1_payload_store_dashboard(batch, redis_url, tmp_path):
    """One run covering: both transports, the ASN.1 payload, the Redis store (where installed) and
    the dashboard attached to the live run (it keeps serving after the run until Ctrl-C)."""
    store = redis_url or "sqlite"
    p = subprocess.Popen([*ISAC, "live", SMOKE, "--pace", "max", "--transport", "both", "--payload", "asn1", "--store",
                          store, "--out", tmp_path, "--dashboard", "127.0.0.1:0"], cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    err: list[str] = []
    threading.Thread(target=lambda: [err.append(x.rstrip()) for x in p.stderr], daemon=True).start()
    deadline = time.monotonic() + 120
    while not any("dashboard still serving at" in ln for ln in err):
        assert p.poll() is None and time.monotonic() < deadline, err
        time.sleep(0.05)
    url = next(ln for ln in err if "dashboard still serving at" in ln).split(" at ", 1)[1].split(";")[0]
    import urllib.request

    with urllib.request.urlopen(url + "api/state?cpi=latest", timeout=10) as r:
        state = json.loads(r.read())
    p.send_signal(signal.SIGINT)
    assert p.wait(30) == 0, err
    assert state["cpi"] == state["last_cpi"] == 2 and len(state["tracks"]) >= 1
    d = tmp_path / "runs" / "smoke" / "baseline" / "seed-7"
    live = _record(d)["live"]
    assert live["indications_received"] == live["queue_received"] == 3 and live["both_mismatches"] == 0
    assert any("3 report(s) arrived on both, 0 differ" in ln for ln in err)
    lat = pd.read_parquet(d / "latency.parquet")
    # the same CPIs via both paths, each timed from the one gNB-side timestamp
    assert sorted(lat[lat.stage == "tx"].cpi) == sorted(lat[lat.stage == "queue"].cpi) == [0, 1, 2]
    # the ASN.1 payload decodes to the same reports: same tracks as the batch run
    assert _record(d)["artifacts"]["tracks"] == _record(batch)["artifacts"]["tracks"]
    # the store holds what the xApp published, CPI by CPI, and the truth for the dashboard
    from isac_cli.live.store import open_store

    s = open_store(store, d, "smoke/baseline/seed-7")
    rows = s.state_rows(10)
    tracks = pd.read_parquet(d / "tracks.parquet")
    assert len(rows["tracks"]) == len(tracks) and [t["x_m"] for t in rows["tracks"]] == pytest.approx(list(tracks.x_m))
    assert len(rows["truth"]) == 3 and s.last_cpi() == 2 and s.meta()["run_id"] == "smoke/baseline/seed-7"
    assert [t["x_m"] for t in state["tracks"]] == pytest.approx(list(tracks[tracks.cpi == 2].x_m))
    # the operator display's inputs: the CPI's decoded detections (as the xApp got them) and the
    # gNB's heat-map of the pair, written because a dashboard was attached
    det = pd.read_parquet(d / "detections.parquet")
    now = s.cpi_rows(2)
    assert [x["excess_range_m"] for x in now["detections"]] == pytest.approx(list(det[det.cpi == 2].excess_range_m))
    assert [m["pair"] for m in now["rdmaps"]] == [0] and len(state["rdmaps"]) == 1 and len(state["detections"]) >= 1
    s.close()
    if redis_url is None:
        pytest.skip("redis-server not installed: the store part ran on SQLite")


# --- single processes -----------------------------------------------------------------------

class Proc:
    """One live process started directly (no supervisor), its stdout/stderr lines collected."""

    def __init__(self, role: str, spec: Spec, secret: bytes | None = None):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.role = role
        fds: tuple[int, ...] = ()
        if secret is not None:  # as the supervisor hands it over: a pipe named in the spec
            fds = (admission.hand_over(secret),)
            spec = dataclasses.replace(spec, extra={**spec.extra, "secret_fd": fds[0]})
        self.p = subprocess.Popen([sys.executable, "-m", "isac_cli.live.node", role, spec.to_json()], cwd=ROOT,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, pass_fds=fds)
        for fd in fds:
            os.close(fd)
        self.out: queue.Queue = queue.Queue()
        self.err: list[str] = []
        threading.Thread(target=lambda: [self.out.put(x.strip()) for x in self.p.stdout], daemon=True).start()
        threading.Thread(target=lambda: [self.err.append(x.rstrip()) for x in self.p.stderr], daemon=True).start()

    def ready(self, timeout=60) -> dict:
        line = self.out.get(timeout=timeout)
        assert line.startswith("ready"), (line, self.err)
        return dict(kv.split("=", 1) for kv in line.split()[1:])

    def wait_err(self, text: str, timeout=60) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for ln in list(self.err):
                if text in ln:
                    return ln
            assert self.p.poll() is None or text in " ".join(self.err), (self.role, self.err)
            time.sleep(0.05)
        raise AssertionError(f"{self.role}: no line with {text!r}: {self.err}")

    def wait_count(self, text: str, n: int, timeout=30) -> None:
        deadline = time.monotonic() + timeout
        while len(self.lines(text)) < n:
            assert time.monotonic() < deadline, (self.role, text, n, self.err)
            time.sleep(0.05)

    def lines(self, text: str) -> list[str]:
        return [ln for ln in self.err if text in ln]

    def stop(self) -> int:
        if self.p.poll() is None:
            self.p.terminate()
        return self.p.wait(20)


def _long_manifest(tmp_path: Path, num_cpi: int) -> Path:
    m = tmp_path / "long.yaml"
    # the smoke transit slowed to 0.5 m/s lasts 256 CPIs: a stream longer than the test needs
    m.write_text(f"campaign: smoke_long\nextends: {SMOKE}\nnum_cpi: {num_cpi}\nconfigurations: {{baseline: {{}}}}\n"
                 "targets:\n  - {name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], "
                 "end_m: [27.0, 42.0, 55.0], speed_mps: 0.5}, rcs: {kind: explicit, rcs_dbsm: 13.9}}\n")
    return m


def _spec(manifest: Path, run_dir: Path, **kw) -> Spec:
    return Spec.for_run(load_campaign(manifest), "baseline", 7, run_dir, **kw)


def test_malformed_frames_rejected_and_ric_keeps_serving(tmp_path):
    spec = _spec(SMOKE, tmp_path, pace="max")
    ric = Proc("ric", spec)
    ports = ric.ready()
    e2_port = int(ports["e2"])
    try:
        def conn():
            return socket.create_connection(("127.0.0.1", e2_port))

        # 1. garbage payload in a well-formed frame: rejected, the same connection keeps working
        s = conn()
        s.sendall(frame(b"\xff\x00garbage"))
        s.sendall(frame(e2ap.encode(e2ap.E2Message("E2setupRequest", {
            "TransactionID": 9, "GlobalE2node-ID": e2ap.global_gnb_id(spec.e2_node_id), "RANfunctionsAdded": [{
                "ranFunctionID": 99, "ranFunctionDefinition": b"x", "ranFunctionRevision": 1,
                "ranFunctionOID": "1.3.6.1.3"}], "E2nodeComponentConfigAddition": e2ap.component_config_addition()}))))
        n = struct.unpack(">I", s.recv(4))[0]
        resp = e2ap.decode(s.recv(n, socket.MSG_WAITALL))
        assert resp.name == "E2setupResponse" and resp.get("TransactionID") == 9
        # 2. a valid PDU this side may not send (an xApp's subscription request on the node port)
        s.sendall(frame(e2ap.encode(e2ap.E2Message("RICsubscriptionDeleteRequest", {
            "RICrequestID": e2ap.request_id(1, 1), "RANfunctionID": 200}))))
        s.close()
        # 3. an oversized length; 4. a frame truncated by the sender's close
        s = conn()
        s.sendall(struct.pack(">I", 1 << 30))
        s.close()
        s = conn()
        s.sendall(struct.pack(">I", 100) + b"only this")
        s.close()
        ric.wait_count("rejected", 4)  # connections are served concurrently: lines in any order
        time.sleep(0.3)
        rejected = ric.lines("rejected")
        assert len(rejected) == 4, ric.err  # one line per bad frame
        assert all(len(ln.splitlines()) == 1 for ln in rejected)
        assert ric.p.poll() is None
        # ... and it still serves a whole run: gNB and xApp through the same RIC
        spec = _spec(SMOKE, tmp_path, pace="max", ric_e2_port=e2_port, ric_xapp_port=int(ports["xapp"]))
        gnb = Proc("gnb", spec)
        xapp = Proc("xapp", spec)
        assert xapp.p.wait(60) == 0, xapp.err
        assert "done: 3 CPI(s) tracked" in " ".join(xapp.err)
        assert len(pd.read_parquet(tmp_path / "tracks.parquet")) > 0
        assert gnb.stop() == 0
    finally:
        assert ric.stop() == 0


def _recv(s: socket.socket) -> bytes:
    head = s.recv(4, socket.MSG_WAITALL)
    if len(head) < 4:
        return b""
    return s.recv(struct.unpack(">I", head)[0], socket.MSG_WAITALL)


def _setup_request(node_id: int, tid: int = 3) -> bytes:
    return frame(e2ap.encode(e2ap.E2Message("E2setupRequest", {
        "TransactionID": tid, "GlobalE2node-ID": e2ap.global_gnb_id(node_id), "RANfunctionsAdded": [{
            "ranFunctionID": 200, "ranFunctionDefinition": b"x", "ranFunctionRevision": 1,
            "ranFunctionOID": "1.3.6.1.3"}], "E2nodeComponentConfigAddition": e2ap.component_config_addition()})))


def test_ric_admits_only_this_runs_processes(tmp_path):
    """A RIC holding the run's secret refuses a rogue E2 node (E2 SETUP FAILURE, one line), one
    that answers the challenge with the wrong secret or role, and a node with the right secret
    but another global E2 node id; the run's own gNB and xApp, handed the secret, complete a run."""
    secret = admission.new_secret()
    spec = _spec(SMOKE, tmp_path, pace="max")
    ric = Proc("ric", spec, secret)
    ports = ric.ready()
    e2_port, xapp_port = int(ports["e2"]), int(ports["xapp"])
    try:
        # 1. a rogue node that speaks E2AP straight away
        s = socket.create_connection(("127.0.0.1", e2_port), timeout=10)
        assert _recv(s).startswith(admission.MAGIC)  # the challenge comes first
        s.sendall(_setup_request(spec.e2_node_id))
        resp = e2ap.decode(_recv(s))
        assert resp.name == "E2setupFailure" and resp.get("TransactionID") == 3
        assert _recv(s) == b""  # and the connection is closed
        s.close()
        # 2. a wrong secret, and the right secret under the wrong role (an xApp's answer on the node port)
        for key, role in ((admission.new_secret(), "node"), (secret, "xapp")):
            s = socket.create_connection(("127.0.0.1", e2_port), timeout=10)
            s.sendall(frame(admission.answer(key, role, _recv(s))))
            assert _recv(s) == b""  # refused: closed without a word
            s.close()
        # 3. the right secret, another node id: E2 SETUP FAILURE
        s = socket.create_connection(("127.0.0.1", e2_port), timeout=10)
        s.sendall(frame(admission.answer(secret, "node", _recv(s))))
        s.sendall(_setup_request(spec.e2_node_id + 1))
        assert e2ap.decode(_recv(s)).name == "E2setupFailure"
        s.close()
        ric.wait_count("refused", 4)
        assert len(ric.lines("not one of this run's processes")) == 3, ric.err
        assert len(ric.lines("is not one of this run's declared nodes")) == 1, ric.err
        # ... the run's own processes get through and complete the run
        spec = _spec(SMOKE, tmp_path, pace="max", ric_e2_port=e2_port, ric_xapp_port=xapp_port)
        gnb = Proc("gnb", spec, secret)
        xapp = Proc("xapp", spec, secret)
        assert xapp.p.wait(60) == 0, xapp.err
        assert "done: 3 CPI(s) tracked" in " ".join(xapp.err)
        assert gnb.stop() == 0
        # an xApp without the secret is refused and says so in one line
        rogue = Proc("xapp", spec)
        assert rogue.p.wait(60) != 0
        assert rogue.err[-1] == "xapp: error: ConnectionError: the RIC closed the connection", rogue.err
    finally:
        assert ric.stop() == 0
    assert ric.err[-1].endswith("3 indication(s) relayed, 0 frame(s) rejected, 5 connection(s) or E2 SETUP(s) "
                                "refused"), ric.err


def test_killed_xapp_leaves_gnb_and_ric_running_and_a_new_one_resubscribes(tmp_path):
    # a long stream (200 CPIs of 0.25 s) that the test stops itself: nothing waits for its end
    m = _long_manifest(tmp_path, 200)
    ric = Proc("ric", _spec(m, tmp_path))
    ports = ric.ready()
    spec = _spec(m, tmp_path, pace="0.25", ric_e2_port=int(ports["e2"]), ric_xapp_port=int(ports["xapp"]))
    gnb = Proc("gnb", spec)
    try:
        gnb.ready()
        first = Proc("xapp", spec)
        first.ready()
        assert first.wait_err("tracking from CPI").endswith("tracking from CPI 0")
        time.sleep(0.6)  # a few more CPIs reach it
        first.p.send_signal(signal.SIGKILL)
        assert first.p.wait(10) == -signal.SIGKILL
        ric.wait_err("disconnected: deleting its 1 subscription(s)")
        gnb.wait_err("subscription (1, 1) deleted")
        assert gnb.p.poll() is None and ric.p.poll() is None  # both still running
        second = Proc("xapp", spec)
        second.ready()  # ready = subscribed again through the RIC
        gnb.wait_count("subscription (1, 1) admitted", 2)  # the gNB logs it just after it answers
        # indications flow to the new subscription: it tracks from a CPI after the first one's
        first_cpi = int(second.wait_err("tracking from CPI").rsplit(" ", 1)[1])
        assert first_cpi > 0
        assert second.stop() == 0
        assert "stopped after" in second.err[-1]
        assert gnb.p.poll() is None and ric.p.poll() is None
    finally:
        assert gnb.stop() == 0
        assert ric.stop() == 0


def _children(pid: int) -> dict[str, int]:
    """{role: pid} of the live processes whose parent is ``pid`` (from /proc)."""
    out = {}
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            stat = (p / "stat").read_text()
            cmd = (p / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and b"isac_cli.live.node" in cmd:
            out[cmd[cmd.index(b"isac_cli.live.node") + 1].decode()] = int(p.name)
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    st = Path(f"/proc/{pid}/stat")
    return st.exists() and st.read_text().rsplit(")", 1)[1].split()[0] != "Z"


def _settle(err: list[str], prefix: str, timeout=10) -> None:
    """Wait until the stderr reader has a line starting with ``prefix`` (the process has exited)."""
    deadline = time.monotonic() + timeout
    while not any(ln.startswith(prefix) for ln in err) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.2)


def _start_supervised(tmp_path: Path):
    m = _long_manifest(tmp_path, 200)  # stopped by the test long before its end
    p = subprocess.Popen([*ISAC, "live", str(m), "--pace", "0.25", "--out", str(tmp_path / "out")], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err: list[str] = []
    threading.Thread(target=lambda: [err.append(x.rstrip()) for x in p.stderr], daemon=True).start()
    deadline = time.monotonic() + 60
    while not any("stream starts" in ln for ln in err):
        assert p.poll() is None and time.monotonic() < deadline, err
        time.sleep(0.05)
    kids = _children(p.pid)
    assert set(kids) == {"ric", "gnb", "xapp"}
    return p, err, kids


def test_crashed_process_stops_the_others_with_one_line(tmp_path):
    p, err, kids = _start_supervised(tmp_path)
    os.kill(kids["gnb"], signal.SIGKILL)
    assert p.wait(30) == 1
    _settle(err, "error:")
    lines = [ln for ln in err if ln.startswith("error:")]
    assert lines == [f"error: live: gnb (pid {kids['gnb']}) was killed by SIGKILL; stopping ric, xapp"], err
    assert not any(_alive(pid) for pid in kids.values())
    assert not (tmp_path / "out" / "runs" / "smoke_long" / "baseline" / "seed-7" / "run.yaml").exists()


def test_ctrl_c_stops_every_process(tmp_path):
    p, err, kids = _start_supervised(tmp_path)
    p.send_signal(signal.SIGINT)
    assert p.wait(30) == 130
    _settle(err, "interrupted:")
    assert any(ln.startswith("interrupted: stopped ric, gnb, xapp") for ln in err), err
    assert not any(_alive(pid) for pid in kids.values())
    assert not any("Traceback" in ln for ln in err), err


@pytest.mark.parametrize("store, needle", [
    ("sqlite:///proc/no/such/track.db", "cannot open the SQLite track store"),
    ("sqlite:///tmp/isac-no-such-dir-4f2a/track.db", "no such directory /tmp/isac-no-such-dir-4f2a"),
    ("redis://127.0.0.1:1/0", "cannot reach the Redis track store"),
])
def test_an_unusable_store_leaves_a_complete_run_untouched(batch, tmp_path, store, needle):
    """The store is opened before any run directory is touched: one line naming --store, exit 2,
    and the complete run (here the batch run, copied) keeps its record and artifacts."""
    out = tmp_path / "out"
    d = out / "runs" / "smoke" / "baseline" / "seed-7"
    shutil.copytree(batch, d)
    before = {p.name: p.read_bytes() for p in d.iterdir() if p.is_file()}
    r = _isac("live", SMOKE, "--pace", "max", "--store", store, "--out", out, timeout=60)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith(f"error: --store {store}: ") and needle in lines[0], r.stderr
    assert {p.name: p.read_bytes() for p in d.iterdir() if p.is_file()} == before
    fresh = tmp_path / "fresh"
    r = _isac("live", SMOKE, "--pace", "max", "--store", store, "--out", fresh, timeout=60)
    assert r.returncode == 2 and not fresh.exists(), r.stderr
    assert not Path("/tmp/isac-no-such-dir-4f2a").exists()  # a mistyped store path makes no folders


def _children_of_run(out: Path) -> list[int]:
    """Pids of live processes whose command line names ``out`` (their spec carries the run dir)."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if "isac_cli.live.node" in cmd and str(out) in cmd:
                pids.append(int(d.name))
    return pids


@pytest.mark.parametrize("delay_s", [1.0, 2.0])
def test_sigterm_to_the_launcher_leaves_no_process_behind(tmp_path, delay_s):
    """`kill` of `isac live` while its processes start (or stream): every one of them stops, also one
    still importing when the launcher goes (it watches the launcher's pid, not its parent of then)."""
    out = tmp_path / "out"
    p = subprocess.Popen([*ISAC, "live", SMOKE, "--pace", "radio", "--out", str(out)], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay_s)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=60)
    deadline = time.monotonic() + 20.0  # a child notices within 0.25 s, then exits within 3 s
    while _children_of_run(out) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = _children_of_run(out)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes left behind: {left}"
    assert not (out / "runs" / "smoke" / "baseline" / "seed-7" / "run.yaml").exists()


def test_a_child_whose_launcher_is_gone_before_it_watches_exits():
    """The launcher's pid comes in the environment: a child that reaches its watch only after the
    launcher died (re-parented, e.g. to pid 1) still sees it gone and exits, instead of waiting for
    its start-up timeout."""
    from isac_cli.live.proc import LAUNCHER_PID_VARIABLE

    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a pid that is no longer this child's parent
    code = "from isac_cli.live.proc import install_signals; install_signals(); import time; time.sleep(60)"
    child = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT,
                             env={**os.environ, LAUNCHER_PID_VARIABLE: str(gone.pid)})
    try:
        assert child.wait(timeout=20) == 1  # noticed within 0.25 s, then 3 s for its own stop
    finally:
        if child.poll() is None:
            child.kill()


def test_a_dashboard_address_in_use_is_refused_before_anything_starts(batch, tmp_path):
    """--dashboard on a port another socket holds: one line, exit 2, before the processes start,
    so a complete run in --out keeps its record."""
    out = tmp_path / "out"
    d = out / "runs" / "smoke" / "baseline" / "seed-7"
    shutil.copytree(batch, d)
    before = (d / "run.yaml").read_bytes()
    with socket.create_server(("127.0.0.1", 0)) as held:
        port = held.getsockname()[1]
        r = _isac("live", SMOKE, "--pace", "max", "--dashboard", f"127.0.0.1:{port}", "--out", out, timeout=60)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith(f"error: --dashboard 127.0.0.1:{port}: cannot listen there"), r.stderr
    assert (d / "run.yaml").read_bytes() == before


def test_following_a_complete_batch_run_reads_it_and_writes_nothing_there(batch):
    """`isac dashboard --follow --run <batch run>` used to create an empty live.sqlite in the run
    directory, which every later playback then preferred (an empty run)."""
    pytest.importorskip("fastapi")
    from isac_cli.live.dashboard import open_source

    before = sorted(p.name for p in batch.iterdir())
    src = open_source(batch, live=True)
    assert sorted(p.name for p in batch.iterdir()) == before  # no store created
    assert src.meta()["run_id"] == "smoke/baseline/seed-7" and src.meta()["transport"] == "batch"
