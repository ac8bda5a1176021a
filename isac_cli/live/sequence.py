"""The xApp's intake: each CPI accepted once, in order, from the streams it subscribed to.

Each gNB (one per cell) sends every CPI of the run in order, one report per pair of its cell (a
CPI lost whole as empty reports flagged ``dropped``), over its own TCP connection, so each
cell's stream is strictly sequential; the cells' streams are not in step with one another (at
``--pace max`` one gNB may be several CPIs ahead). Anything else is not the gNBs': a report of a
CPI already tracked or being assembled again (a replay or a duplicate), a CPI ahead of the next
one due *on its own stream* (a CPI "from the future"), a CPI beyond the run, or a report claiming
another pair count than its cell has. Such reports are rejected and counted, never tracked, so
they cannot move a track; a restarted xApp starts at whichever CPI arrives first on each stream.

A CPI goes to the tracker when every stream has delivered it, in CPI order. A CPI one stream
can no longer deliver (it started after it) is passed over when a later CPI completes.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class CpiSequencer:
    """Assemble CPIs from reports: :meth:`offer` returns the reports of a CPI (ordered by pair)
    once every pair has arrived, else None; rejections are counted by reason in :attr:`rejected`.

    num_cpi : CPIs of the run (0 .. num_cpi - 1); num_pairs : reports per CPI (all cells);
    pair_streams : the stream (cell) of each pair, indexed like ``pair`` (default: one stream).
    """

    num_cpi: int
    num_pairs: int
    pair_streams: list[int] | None = None
    rejected: dict[str, int] = field(default_factory=dict)
    last_reason: str | None = None  # why the latest offer was rejected (None: it was accepted)
    passed_over: list[int] = field(default_factory=list)  # CPIs some stream never delivered

    def __post_init__(self):
        streams = list(self.pair_streams) if self.pair_streams is not None else [0] * self.num_pairs
        if len(streams) != self.num_pairs:
            raise ValueError(f"pair_streams: {len(streams)} entries for {self.num_pairs} pairs")
        self._stream = streams
        ids = sorted(set(streams))
        # the header's pairs_in_cpi is the sending gNB's own pair count
        self._size = {s: streams.count(s) for s in ids}
        self._next: dict[int, int | None] = {s: None for s in ids}  # per stream: the CPI it is sending
        self._got: dict[int, dict[int, object]] = {s: {} for s in ids}  # per stream: pair -> item of _next
        self._done: dict[int, dict[int, dict[int, object]]] = {}  # cpi -> stream -> its items
        self._emitted = -1

    @property
    def next_cpi(self) -> int | None:
        """The earliest CPI a stream is assembling (None before any report)."""
        got = [c for c in self._next.values() if c is not None]
        return min(got) if got else None

    def _reject(self, why: str) -> None:
        self.rejected[why] = self.rejected.get(why, 0) + 1
        self.last_reason = why

    @property
    def num_rejected(self) -> int:
        return sum(self.rejected.values())

    def offer(self, cpi: int, pair: int, pairs_in_cpi: int, item) -> list | None:
        """One report's place in its stream; the CPI's items (by pair) when it is complete."""
        self.last_reason = None
        if not 0 <= cpi < self.num_cpi:
            self._reject("a CPI outside the run")
            return None
        if not 0 <= pair < self.num_pairs or pairs_in_cpi != self._size[self._stream[pair]]:
            self._reject("a pair count or pair the run does not have")
            return None
        s = self._stream[pair]
        if self._next[s] is None:
            self._next[s] = max(cpi, self._emitted + 1)  # the first CPI this subscription sees
        nxt, got = self._next[s], self._got[s]
        if cpi < nxt or (cpi == nxt and pair in got) or cpi <= self._emitted:
            self._reject("a CPI already tracked (replayed or duplicated)")
            return None
        if cpi > nxt:
            self._reject("a CPI ahead of the next one due")
            return None
        got[pair] = item
        if len(got) < self._size[s]:
            return None
        self._done.setdefault(cpi, {})[s] = got
        self._got[s], self._next[s] = {}, cpi + 1
        if len(self._done[cpi]) < len(self._size):
            return None
        for c in sorted(k for k in self._done if k < cpi):  # a stream that started after them
            self.passed_over.append(c)
            del self._done[c]
        parts = self._done.pop(cpi)
        self._emitted = cpi
        items = {p: it for part in parts.values() for p, it in part.items()}
        return [items[p] for p in sorted(items)]
