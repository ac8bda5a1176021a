"""The xApp's intake (isac_cli.live.sequence): every CPI once, in order; anything else rejected."""

from isac_cli.live.sequence import CpiSequencer


def _feed(seq, stream):
    tracked = []
    for cpi, pair in stream:
        got = seq.offer(cpi, pair, seq.num_pairs, (cpi, pair))
        if got is not None:
            tracked.append((cpi, [it[1] for it in got]))
    return tracked


def test_a_well_formed_stream_is_tracked_cpi_by_cpi_pairs_in_order():
    seq = CpiSequencer(num_cpi=4, num_pairs=2)
    tracked = _feed(seq, [(0, 0), (0, 1), (1, 1), (1, 0), (2, 0), (2, 1), (3, 0), (3, 1)])
    assert tracked == [(0, [0, 1]), (1, [0, 1]), (2, [0, 1]), (3, [0, 1])] and seq.num_rejected == 0


def test_replays_and_cpis_from_the_future_are_rejected_and_counted():
    """The issue's attack: the real stream 0..10 with an early CPI replayed after 5 and CPI 63 sent
    ahead of time. Only the real CPIs are tracked, each once, in order."""
    seq = CpiSequencer(num_cpi=64, num_pairs=1)
    stream = [(c, 0) for c in range(6)] + [(3, 0)] + [(c, 0) for c in range(6, 11)] + [(63, 0)]
    tracked = _feed(seq, stream)
    assert [c for c, _ in tracked] == list(range(11))
    assert seq.rejected == {"a CPI already tracked (replayed or duplicated)": 1, "a CPI ahead of the next one due": 1}
    assert _feed(seq, [(11, 0)]) == [(11, [0])]  # the real stream goes on


def test_duplicates_outside_the_run_and_foreign_pairs_are_rejected():
    seq = CpiSequencer(num_cpi=3, num_pairs=2)
    assert _feed(seq, [(0, 0), (0, 0), (0, 1), (5, 0), (1, 2), (-1, 0)]) == [(0, [0, 1])]
    assert seq.rejected == {"a CPI already tracked (replayed or duplicated)": 1, "a CPI outside the run": 2,
                            "a pair count or pair the run does not have": 1}
    assert seq.offer(1, 0, 3, None) is None and seq.last_reason == "a pair count or pair the run does not have"


def test_a_restarted_xapp_starts_at_the_first_cpi_it_receives():
    seq = CpiSequencer(num_cpi=64, num_pairs=1)
    assert [c for c, _ in _feed(seq, [(17, 0), (18, 0), (19, 0)])] == [17, 18, 19] and seq.num_rejected == 0
