"""Who may talk to the RIC: the E2 node and the xApp of this run, and nobody else on the host.

The supervisor draws a per-run secret (32 random bytes) and hands it to each of its processes
through an inherited pipe: the spec names only the pipe's descriptor (``extra["secret_fd"]``),
never the secret, because a command line, the environment and files can be read by other
processes. On every connection the RIC speaks first, a challenge frame
``ISAC-AUTH1 || nonce`` (32 random bytes); the peer answers, before any E2AP,
``ISAC-AUTH1 || HMAC-SHA256(secret, role || nonce)`` with ``role`` ``node`` or ``xapp``. A peer
that answers wrong, or sends E2AP first, is refused: an E2 SETUP REQUEST gets an E2 SETUP FAILURE,
anything else nothing; one log line; the connection is closed. An authenticated E2 node must also
present the run's declared global E2 node id (:attr:`~isac_cli.live.proc.Spec.e2_node_id`).

The E2AP of the plane has no authentication of its own (deployments put E2 under TLS or
IPsec); this is the closest this host offers without certificates, and it rests on the secret
never leaving the supervisor's process tree.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets

MAGIC = b"ISAC-AUTH1"
NONCE_BYTES = 32
SECRET_BYTES = 32
ROLES = ("node", "xapp")


def new_secret() -> bytes:
    return secrets.token_bytes(SECRET_BYTES)


def hand_over(secret: bytes) -> int:
    """A pipe's read end holding ``secret`` (for ``pass_fds``); the caller closes it once the
    child has started."""
    r, w = os.pipe()
    os.write(w, secret)
    os.close(w)
    return r


def read_secret(extra: dict) -> bytes | None:
    """The run's secret from the inherited pipe named in a spec's ``extra`` (read once, the
    descriptor closed), or None for a process started without one (a test driving a process
    directly): then the RIC admits by node id alone."""
    fd = extra.get("secret_fd")
    if fd is None:
        return None
    try:
        data = os.read(int(fd), SECRET_BYTES + 1)
    finally:
        os.close(int(fd))
    if len(data) != SECRET_BYTES:
        raise ValueError(f"the run secret from the supervisor has {len(data)} bytes, expected {SECRET_BYTES}")
    return data


def challenge() -> tuple[bytes, bytes]:
    """``(frame payload, nonce)`` of a new challenge."""
    nonce = secrets.token_bytes(NONCE_BYTES)
    return MAGIC + nonce, nonce


def answer(secret: bytes, role: str, challenge_payload: bytes) -> bytes:
    """The answer frame payload to a challenge; ValueError if it is not one."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}")
    if len(challenge_payload) != len(MAGIC) + NONCE_BYTES or not challenge_payload.startswith(MAGIC):
        raise ValueError("the RIC's first frame is not an admission challenge")
    nonce = challenge_payload[len(MAGIC):]
    return MAGIC + hmac.new(secret, role.encode() + nonce, hashlib.sha256).digest()


def verify(secret: bytes, role: str, nonce: bytes, answer_payload: bytes) -> bool:
    """Whether ``answer_payload`` proves knowledge of ``secret`` for this ``role`` and ``nonce``."""
    want = MAGIC + hmac.new(secret, role.encode() + nonce, hashlib.sha256).digest()
    return hmac.compare_digest(want, bytes(answer_payload))
