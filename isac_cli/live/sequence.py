"""The xApp's intake: each CPI accepted once, in order, from the stream it subscribed to.

The gNB sends every CPI of the run in order, one report per pair (a CPI lost whole as empty
reports flagged ``dropped``), over TCP, so a well-formed stream is strictly sequential. Anything
else is not the gNB's: a report of a CPI already tracked or being assembled again (a replay or a
duplicate), a CPI ahead of the next one due (a CPI "from the future"), a CPI beyond the run, or
a report claiming more pairs than the run has. Such reports are rejected and counted, never
tracked, so they cannot move a track; a restarted xApp starts at whichever CPI arrives first.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class CpiSequencer:
    """Assemble CPIs from reports: :meth:`offer` returns the reports of a CPI once all its pairs
    have arrived (in order), else None; rejections are counted by reason in :attr:`rejected`.

    num_cpi : CPIs of the run (0 .. num_cpi - 1); num_pairs : reports per CPI.
    """

    num_cpi: int
    num_pairs: int
    next_cpi: int | None = None  # the CPI being assembled (None until the first report)
    got: dict[int, object] = field(default_factory=dict)  # pair -> item of next_cpi
    rejected: dict[str, int] = field(default_factory=dict)
    last_reason: str | None = None  # why the latest offer was rejected (None: it was accepted)

    def _reject(self, why: str) -> None:
        self.rejected[why] = self.rejected.get(why, 0) + 1
        self.last_reason = why

    @property
    def num_rejected(self) -> int:
        return sum(self.rejected.values())

    def offer(self, cpi: int, pair: int, pairs_in_cpi: int, item) -> list | None:
        """One report's place in the stream; the CPI's items (by pair) when it is complete."""
        self.last_reason = None
        if not 0 <= cpi < self.num_cpi:
            self._reject("a CPI outside the run")
            return None
        if pairs_in_cpi != self.num_pairs or not 0 <= pair < self.num_pairs:
            self._reject("a pair count or pair the run does not have")
            return None
        if self.next_cpi is None:
            self.next_cpi = cpi  # the first CPI this subscription sees
        if cpi < self.next_cpi or (cpi == self.next_cpi and pair in self.got):
            self._reject("a CPI already tracked (replayed or duplicated)")
            return None
        if cpi > self.next_cpi:
            self._reject("a CPI ahead of the next one due")
            return None
        self.got[pair] = item
        if len(self.got) < self.num_pairs:
            return None
        items = [self.got[k] for k in sorted(self.got)]
        self.got = {}
        self.next_cpi = cpi + 1
        return items
