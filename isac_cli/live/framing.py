"""Message framing on a stream socket: E2AP would ride SCTP (message boundaries kept); this
host has no SCTP (:func:`sctp_available`), so each message is a frame on TCP over loopback:

    offset size  field
    0      4     length   u32 big-endian, 1..MAX_FRAME
    4      n     payload  (one E2AP PDU, or one queue-path message)

A receiver rejects a frame it cannot use with one line and keeps serving: an undecodable payload
is skipped (the stream stays in step), a zero or oversized length or a stream that ends inside a
frame closes that one connection (no resynchronising a byte stream), never the server.
"""

from __future__ import annotations

import socket
import struct

LENGTH = struct.Struct(">I")
MAX_FRAME = 1 << 20  # 1 MiB: far above any E2AP PDU of this plane (an indication is < 600 bytes)


class FrameError(Exception):
    """A frame that ends the connection: bad length or truncated by the peer's close."""


class Closed(Exception):
    """The peer closed the connection between frames (a clean end)."""


def sctp_available() -> tuple[bool, str]:
    """(whether this kernel offers SCTP sockets, why not)."""
    proto = getattr(socket, "IPPROTO_SCTP", None)
    if proto is None:
        return False, "this Python has no socket.IPPROTO_SCTP"
    try:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM, proto)
    except OSError as exc:
        return False, f"socket(AF_INET, SOCK_STREAM, IPPROTO_SCTP): {exc.strerror or exc}"
    s.close()
    return True, ""


def frame(payload: bytes) -> bytes:
    n = len(payload)
    if not 0 < n <= MAX_FRAME:
        raise FrameError(f"cannot frame a payload of {n} bytes (1..{MAX_FRAME})")
    return LENGTH.pack(n) + payload


def send_frame(sock: socket.socket, payload: bytes) -> None:
    sock.sendall(frame(payload))


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            break
        buf += chunk
    return bytes(buf)


def recv_frame(sock: socket.socket) -> bytes:
    """The next frame's payload; :class:`Closed` at a clean end, :class:`FrameError` otherwise."""
    head = _recv_exact(sock, LENGTH.size)
    if not head:
        raise Closed()
    if len(head) < LENGTH.size:
        raise FrameError(f"truncated frame: {len(head)} of {LENGTH.size} length bytes before the peer closed")
    (n,) = LENGTH.unpack(head)
    if not 0 < n <= MAX_FRAME:
        raise FrameError(f"frame length {n} outside 1..{MAX_FRAME}")
    body = _recv_exact(sock, n)
    if len(body) < n:
        raise FrameError(f"truncated frame: {len(body)} of {n} payload bytes before the peer closed")
    return body


def frames(sock: socket.socket, lost, closed=None):
    """The payloads of the frames on ``sock`` until the peer closes between frames (then
    ``closed()``, if given) or the connection fails (``lost(reason)``)."""
    while True:
        try:
            data = recv_frame(sock)
        except Closed:
            if closed is not None:
                closed()
            return
        except (FrameError, OSError) as exc:
            lost(exc)
            return
        yield data


async def read_frame(reader) -> bytes:
    """asyncio form of :func:`recv_frame` (``reader``: asyncio.StreamReader)."""
    import asyncio

    try:
        head = await reader.readexactly(LENGTH.size)
    except asyncio.IncompleteReadError as exc:
        if not exc.partial:
            raise Closed() from None
        raise FrameError(f"truncated frame: {len(exc.partial)} of {LENGTH.size} length bytes before the peer "
                         "closed") from None
    (n,) = LENGTH.unpack(head)
    if not 0 < n <= MAX_FRAME:
        raise FrameError(f"frame length {n} outside 1..{MAX_FRAME}")
    try:
        return await reader.readexactly(n)
    except asyncio.IncompleteReadError as exc:
        raise FrameError(f"truncated frame: {len(exc.partial)} of {n} payload bytes before the peer closed") from None


def close_socket(sock) -> None:
    """Shut a connection down both ways (the peer sees EOF at once), then close it."""
    import socket

    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    sock.close()
