"""A minimal SAPIENT HLDMM / C2 node: accepts ASM connections, checks and logs every message.

For tests and bench-top integration, not a fusion node. Per connection it reads length-prefixed
frames (4-byte little-endian length, see :mod:`.sapient`), parses each with the official BSI Flex
335 v2.0 schema and checks it against the schema's field options (:func:`.sapient.validate`:
mandatory fields and oneofs, ULID / UUID formats), and enforces the registration handshake: the
first message of a connection must be a Registration, answered with a RegistrationAck (accepted
when valid, refused with the problems as reasons otherwise); later messages must carry the
registered node id. Each frame becomes one JSON line in the log::

    {"event": "message", "peer": ..., "type": "detection_report", "node_id": ..., "valid": true,
     "problems": [], "message": {...the message as protobuf JSON, field names as in the .proto...}}

A frame that does not parse is logged as ``{"event": "rejected", "error": ...}`` and answered with
a SAPIENT Error message; a length prefix beyond :data:`.sapient.MAX_FRAME_BYTES` ends the
connection (the stream cannot be resynchronised).
"""

from __future__ import annotations

import json
import socket
import threading
import uuid
from datetime import datetime, timezone
from pathlib import Path

from google.protobuf.json_format import MessageToDict

from . import sapient as sp

STUB_NODE_ID = str(uuid.uuid5(uuid.NAMESPACE_URL, "isac:c2-stub"))


class C2Stub:
    """The stub server: ``start()`` binds and serves in a thread, ``stop()`` ends it.

    ``listen`` is ``(host, port)`` (port 0: any free one, then read :attr:`port`); ``log`` the
    JSON-lines file (appended to; one line per frame, flushed as written).
    """

    def __init__(self, listen: tuple[str, int], log: Path):
        self.listen, self.log_path = listen, Path(log)
        self.node_id = STUB_NODE_ID
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._srv: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []
        self.count = 0

    @property
    def port(self) -> int:
        return self._srv.getsockname()[1]

    def start(self) -> "C2Stub":
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.log_path, "a", encoding="utf-8")
        self._srv = socket.create_server(self.listen)
        self._srv.settimeout(0.2)
        t = threading.Thread(target=self._accept, daemon=True, name="c2-stub")
        t.start()
        self._threads.append(t)
        return self

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def stop(self) -> None:
        self._stop.set()
        for c in list(self._conns):
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        for t in self._threads:
            t.join(timeout=5.0)
        if self._srv is not None:
            self._srv.close()
        self._fh.close()

    def wait_for(self, n: int, timeout_s: float = 10.0) -> bool:
        """True once ``n`` lines have been logged (tests)."""
        import time

        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if self.count >= n:
                    return True
            time.sleep(0.01)
        return False

    def _log(self, rec: dict) -> None:
        rec = {"t_rx": datetime.now(timezone.utc).isoformat(timespec="microseconds"), **rec}
        line = json.dumps(rec, sort_keys=True)
        with self._lock:
            self._fh.write(line + "\n")
            self._fh.flush()
            self.count += 1

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                conn, addr = self._srv.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            conn.settimeout(None)
            self._conns.append(conn)
            t = threading.Thread(target=self._serve, args=(conn, f"{addr[0]}:{addr[1]}"), daemon=True,
                                 name="c2-stub-conn")
            t.start()
            self._threads.append(t)

    def _send(self, conn: socket.socket, msg) -> None:
        try:
            conn.sendall(sp.frame(msg))
        except OSError:
            pass

    def _serve(self, conn: socket.socket, peer: str) -> None:
        registered: str | None = None
        self._log({"event": "connected", "peer": peer})
        try:
            while not self._stop.is_set():
                try:
                    data = sp.recv_frame(conn)
                except (sp.SapientError, ConnectionError, OSError) as exc:
                    if not self._stop.is_set():
                        self._log({"event": "rejected", "peer": peer, "error": str(exc), "fatal": True})
                    return
                if data is None:
                    return
                try:
                    msg = sp.parse(data)
                except sp.SapientError as exc:
                    self._log({"event": "rejected", "peer": peer, "error": str(exc), "bytes": len(data)})
                    self._send(conn, sp.error_message(self.node_id, data, [str(exc)]))
                    continue
                kind = msg.WhichOneof("content")
                problems = sp.validate(msg)
                if kind == "registration":
                    accepted = not problems
                    if accepted:
                        registered = msg.node_id
                    self._send(conn, sp.registration_ack(self.node_id, msg.node_id, accepted, problems))
                elif registered is None:
                    problems.append(f"{kind} before an accepted Registration")
                elif msg.node_id != registered:
                    problems.append(f"node_id {msg.node_id!r}; this connection registered {registered!r}")
                self._log({"event": "message", "peer": peer, "type": kind, "node_id": msg.node_id,
                           "valid": not problems, "problems": problems,
                           "message": MessageToDict(msg, preserving_proto_field_name=True)})
        finally:
            self._log({"event": "closed", "peer": peer})
            try:
                conn.close()
            except OSError:
                pass


def read_log(path: Path) -> list[dict]:
    """The stub log's lines as dicts."""
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
