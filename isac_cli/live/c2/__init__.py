"""C2 output of the tracks: ASTERIX CAT062 over UDP, SAPIENT (BSI Flex 335 v2.0) over TCP.

A sink takes each CPI's track rows (the :data:`~isac_cli.tracking.types.TRACK_COLUMNS` dicts the
tracker returns) with :meth:`Sink.send_cpi` and is closed once. :func:`open_sinks` builds them
from URLs (``scheme://HOST:PORT``); the scheme picks the class in :data:`SINKS`. The encoders
need the ``c2`` extra (``sapient-msg``, ``protobuf``); ASTERIX is encoded here without a library.
"""

from __future__ import annotations

import socket
from typing import Protocol, Sequence

from ...config.c2 import parse_sink_url


class Sink(Protocol):
    url: str

    def send_cpi(self, cpi: int, t_s: float, rows: Sequence[dict]) -> None: ...

    def close(self) -> None: ...


class AsterixUdpSink:
    """``asterix://HOST:PORT``: one CAT062 data block per CPI (more if it exceeds
    ``max_block_bytes``) in one UDP datagram each; a CPI without tracks sends nothing."""

    def __init__(self, url: str, host: str, port: int, cfg, run_id: str = ""):
        from .asterix import Cat062Encoder

        self.url, self.addr = url, (host, port)
        self.encoder = Cat062Encoder(cfg)
        self.sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
        self.sent = 0

    def send_cpi(self, cpi: int, t_s: float, rows: Sequence[dict]) -> None:
        for block in self.encoder.blocks(list(rows)):
            self.sock.sendto(block, self.addr)
            self.sent += 1

    def close(self) -> None:
        self.sock.close()


def _sapient(url: str, host: str, port: int, cfg, run_id: str = ""):
    from .sapient import SapientTcpSink

    return SapientTcpSink(url, host, port, cfg, run_id)


# scheme -> factory(url, host, port, C2Config, run_id)
SINKS = {"asterix": AsterixUdpSink, "sapient": _sapient}


def open_sinks(urls: Sequence[str], cfg, run_id: str = "") -> list:
    """One sink per URL (raises ValueError naming a bad URL; ConnectionError naming the URL when
    a TCP sink cannot connect). Sinks opened before a failure are closed again."""
    out: list = []
    try:
        for url in urls:
            scheme, host, port = parse_sink_url(url)
            try:
                out.append(SINKS[scheme](url, host, port, cfg, run_id))
            except OSError as exc:  # name the sink: a bare "Connection refused" says not which
                raise ConnectionError(f"--c2 {url}: cannot connect ({exc.strerror or exc})") from None
    except BaseException:
        close_sinks(out)
        raise
    return out


def close_sinks(sinks: Sequence) -> None:
    for s in sinks:
        try:
            s.close()
        except Exception:
            pass
