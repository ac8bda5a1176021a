"""What every live process shares: its spec, one-line logging, signals, the parent watch.

A process is started as ``python -m isac_cli.live.node ROLE SPEC_JSON``. It writes exactly one
line to stdout when it is ready (``ready key=value ...``; the supervisor waits for it) and, for
the gNB and xApp, ``done`` when its stream is over; everything else is one line per event on
stderr, prefixed with the role. SIGINT is ignored (Ctrl-C is the supervisor's: it stops the
processes with SIGTERM); SIGTERM ends the process cleanly; a process whose parent died exits.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

TRANSPORTS = ("e2", "queue", "both")
PACES = ("radio", "max")


@dataclass
class Spec:
    """Everything a live process needs (JSON on its command line)."""

    manifest: str
    configuration: str
    seed: int
    run_dir: str
    transport: str = "e2"
    pace: str = "radio"          # "radio" (one CPI per T_CPI), "max", or a period in seconds
    payload: str = "plain"       # E2SM-SENS payload format: plain | asn1
    store: str = "sqlite"        # "sqlite" (run_dir/live.sqlite), "sqlite:///path", "redis://host:port/db"
    host: str = "127.0.0.1"
    ric_e2_port: int = 0
    ric_xapp_port: int = 0
    gnb_queue_port: int = 0
    xapp_id: int = 1
    e2_node_id: int = 0xE2       # the run's declared gNB id (global E2 node id) of cell 0; cell k's is + k
    num_cells: int = 1           # E2 nodes of the run (one gNB process per cell); the RIC admits these only
    cell: int = 0                # a gNB process: the cell it drives
    start_timeout_s: float = 60.0
    #: time slots of the CPI period shared by concurrent runs (``isac live --parallel``): 0, the
    #: stream starts when its receivers are up; N >= 1, the gNB says ``armed`` and waits for the
    #: launcher's ``go EPOCH_NS`` (CLOCK_MONOTONIC) on stdin, and CPI c then ends at
    #: EPOCH + slot * period / N + (c + 1) * period
    slot: int = 0
    num_slots: int = 0
    #: where the default track store (live.sqlite) lives: the run directory, also while the
    #: artifacts go to an attempt folder (a separate ``isac dashboard --follow`` finds it); "" = run_dir
    track_store_dir: str = ""
    write_artifacts: bool = True
    campaign: str = ""
    config: dict | None = None   # the resolved RunConfig (the supervisor validated the manifest once)
    scene: dict | None = None    # the resolved Scene
    extra: dict = field(default_factory=dict)

    @classmethod
    def for_run(cls, camp, configuration: str, seed: int, run_dir, **kw) -> "Spec":
        """The spec of one run of a loaded campaign, its configuration and scene resolved."""
        return cls(manifest=str(Path(camp.path).resolve()), configuration=configuration, seed=int(seed),
                   run_dir=str(Path(run_dir).resolve()), campaign=camp.name,
                   config=camp.configs[configuration].model_dump(mode="json"),
                   scene=camp.scene.model_dump(mode="json"), **kw)

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "Spec":
        return cls(**json.loads(text))

    @property
    def store_dir(self) -> Path:
        """The folder of the default track store (``live.sqlite``)."""
        return Path(self.track_store_dir or self.run_dir)

    @property
    def uses_e2(self) -> bool:
        return self.transport in ("e2", "both")

    @property
    def uses_queue(self) -> bool:
        return self.transport in ("queue", "both")

    def slot_offset_s(self, t_cpi: float) -> float:
        """Where this run's slot starts in the CPI period [s] (0 without slots)."""
        return self.slot * self.period_s(t_cpi) / self.num_slots if self.num_slots else 0.0

    def period_s(self, t_cpi: float) -> float:
        """Seconds between CPIs: T_CPI at radio pace, 0 at max pace, or the given period."""
        if self.pace == "radio":
            return t_cpi
        if self.pace == "max":
            return 0.0
        return float(self.pace)


class Log:
    """One line per event on stderr, prefixed with the role."""

    def __init__(self, role: str):
        self.role = role
        self._lock = threading.Lock()

    def __call__(self, msg: str) -> None:
        line = " ".join(str(msg).split())
        with self._lock:
            print(f"{self.role}: {line}", file=sys.stderr, flush=True)


def say(line: str) -> None:
    """The supervisor protocol line on stdout (``ready ...`` / ``done``)."""
    print(line, flush=True)


def hold_until(t: float, stop: threading.Event) -> None:
    """Sleep until ``t`` [s, CLOCK_MONOTONIC] or until ``stop`` is set."""
    while True:
        dt = t - time.monotonic()
        if dt <= 0 or stop.is_set():
            return
        stop.wait(min(dt, 0.2))


class Stop(Exception):
    """Raised in the main thread by SIGTERM."""


#: environment variable naming the ``isac live`` launcher's pid to every process it starts
LAUNCHER_PID_VARIABLE = "ISAC_LIVE_LAUNCHER_PID"


def install_signals(on_term=None) -> threading.Event:
    """SIGINT ignored, SIGTERM sets the returned event (and calls ``on_term``); exit if orphaned
    (the launcher, named by :data:`LAUNCHER_PID_VARIABLE`, is no longer the parent)."""
    stop = threading.Event()
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def term(signum, frame):
        stop.set()
        if on_term:
            on_term()

    signal.signal(signal.SIGTERM, term)
    parent = int(os.environ.get(LAUNCHER_PID_VARIABLE) or os.getppid())

    def watch():
        while not stop.is_set():
            time.sleep(0.25)
            if os.getppid() != parent:  # the launcher died: nobody will stop us
                stop.set()
                if on_term:
                    on_term()
                time.sleep(3.0)
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()
    return stop


@dataclass
class RunInfo:
    name: str
    scene: object


def load_run(spec: Spec):
    """(campaign name and scene, run config): from the spec's resolved configuration, else from
    its manifest (validated here)."""
    if spec.config is not None and spec.scene is not None:
        from ..channel.scene import Scene
        from ..config import RunConfig

        return RunInfo(spec.campaign, Scene.model_validate(spec.scene)), RunConfig.model_validate(spec.config)
    from ..campaign.manifest import load_campaign

    camp = load_campaign(Path(spec.manifest))
    if spec.configuration not in camp.configs:
        raise ValueError(f"{spec.manifest}: no configuration {spec.configuration!r} (has {', '.join(camp.configs)})")
    return RunInfo(camp.name, camp.scene), camp.configs[spec.configuration]


def fatal(log: Log, exc: BaseException) -> int:
    log(f"error: {type(exc).__name__}: {exc}")
    return 1
