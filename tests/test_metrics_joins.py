"""The metrics' numpy joins (on-target verdicts, associated states, CLEAR-MOT matching) against
the pandas joins they replace, written out here as the reference: the same frames, value for
value and dtype for dtype, on random run tables that exercise every branch (detections with no
truth, tracks updated by no detection, coasted states after on- and off-target updates, several
tracks in one CPI, unobservable CPIs, two targets)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from isac_cli.metrics.identity import candidates_on_target, clear_mot, objects_from_truth, track_lives
from isac_cli.metrics.run_metrics import (Gates, _states_on_target, _track_verdicts, closest, first_per_group,
                                          on_target, target_observable)
from scipy.optimize import linear_sum_assignment

GATES = Gates()


# -- the pandas reference (the implementation before the numpy joins) ------------------------------
def ref_track_verdicts(truth_t, det, tracks, gates):
    d = det.merge(truth_t[["cpi", "pair", "excess_range_m", "range_rate_mps"]], on=["cpi", "pair"],
                  suffixes=("", "_true"))
    d["on"] = on_target(d.excess_range_m, d.range_rate_mps, d.excess_range_m_true, d.range_rate_mps_true, gates)
    t = tracks.merge(d[["cpi", "pair", "rank", "on"]], left_on=["cpi", "pair", "detection"],
                     right_on=["cpi", "pair", "rank"], how="left")
    t["on"] = t["on"].fillna(False).astype(bool)
    measured = (t.status == "confirmed") & (t.detection >= 0) & ~t.bridged
    t["on"] &= measured
    return t, measured


def ref_states_on_target(t, measured, coasted, tob):
    if coasted:
        t = t.copy()
        upd = t[measured].sort_values("cpi")[["cpi", "track", "on"]].rename(columns={"on": "last_on", "cpi": "cpi_u"})
        co = t[t.status == "coasted"].sort_values("cpi")
        co = pd.merge_asof(co, upd, left_on="cpi", right_on="cpi_u", by="track", allow_exact_matches=False)
        t.loc[t.status == "coasted", "on"] = False
        keep = co[co.last_on.fillna(False).astype(bool)]
        t = pd.concat([t[t.on], keep.drop(columns=["cpi_u", "last_on"]).assign(on=True)], ignore_index=True)
    else:
        t = t[t.on]
    obs = tob[tob.observable][["cpi", "x_m", "y_m", "vx_mps", "vy_mps"]]
    j = obs.merge(t, on="cpi", suffixes=("_true", ""))
    return j.assign(dx=j.x_m - j.x_m_true, dy=j.y_m - j.y_m_true)


def ref_target_observable(truth_t):
    g = truth_t.sort_values(["cpi", "pair"]).groupby("cpi", as_index=False)
    first = g[["t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]].first()
    first["observable"] = g.observable.any().observable.to_numpy()
    return first


def ref_closest(states):
    if not len(states):
        return states.assign(d=[])
    s = states.assign(d=np.hypot(states.dx, states.dy)).sort_values(["cpi", "d", "track"], kind="stable")
    return s.groupby("cpi", as_index=False).first()


def ref_clear_mot(objects, candidates):
    last, out = {}, []
    cand_by = {c: g for c, g in candidates.groupby("cpi")} if len(candidates) else {}
    for c, og in objects.groupby("cpi", sort=True):
        oids = list(og.target)
        cg = cand_by.get(c)
        hids = list(dict.fromkeys(cg.identity)) if cg is not None else []
        d = np.full((len(oids), len(hids)), np.inf)
        if hids:
            oi, hi = {o: k for k, o in enumerate(oids)}, {h: k for k, h in enumerate(hids)}
            for r in cg.itertuples(index=False):
                if r.target in oi:
                    d[oi[r.target], hi[r.identity]] = r.d
        ok = np.isfinite(d)
        match, used_h = {}, set()
        for i, o in enumerate(oids):
            if o in last and last[o] in hids:
                j = hids.index(last[o])
                if ok[i, j] and j not in used_h:
                    match[i] = j
                    used_h.add(j)
        rest_i = [i for i in range(len(oids)) if i not in match]
        rest_j = [j for j in range(len(hids)) if j not in used_h]
        switch = set()
        if rest_i and rest_j:
            sub = d[np.ix_(rest_i, rest_j)]
            fin = sub[np.isfinite(sub)]
            big = 1e9 + (fin.max() if len(fin) else 0.0)
            cost = np.where(np.isfinite(sub), sub, big)
            r, k = linear_sum_assignment(cost)
            for a, b in zip(r, k):
                if cost[a, b] < big:
                    i, j = rest_i[a], rest_j[b]
                    match[i] = j
                    if oids[i] in last and last[oids[i]] != hids[j]:
                        switch.add(i)
        for i, o in enumerate(oids):
            ident = hids[match[i]] if i in match else None
            if ident is not None:
                last[o] = ident
            out.append({"cpi": int(c), "target": o, "identity": ident, "switch": i in switch})
    return pd.DataFrame(out, columns=["cpi", "target", "identity", "switch"])


# -- random run tables ---------------------------------------------------------------------------
def random_run(rng: np.random.Generator, num_cpi: int = 30, num_pairs: int = 2, targets=("uav1", "uav2")):
    rows = []
    for tg in targets:
        for c in range(num_cpi):
            for p in range(num_pairs):
                if rng.random() < 0.1:  # a (cpi, pair) without truth
                    continue
                rows.append({"cpi": c, "t_s": 0.64 * c, "target": tg, "pair": p, "x_m": rng.normal(0, 50),
                             "y_m": rng.normal(0, 50), "z_m": 55.0, "vx_mps": rng.normal(), "vy_mps": rng.normal(),
                             "vz_mps": 0.0, "excess_range_m": rng.uniform(20, 200),
                             "range_rate_mps": rng.normal(0, 3), "observable": bool(rng.random() < 0.8)})
    truth = pd.DataFrame(rows)
    dets = []
    for c in range(num_cpi):
        for p in range(num_pairs):
            for k in range(int(rng.integers(0, 4))):
                t = truth[(truth.cpi == c) & (truth.pair == p)]
                base = t.iloc[int(rng.integers(len(t)))] if len(t) and rng.random() < 0.7 else None
                er = base.excess_range_m + rng.normal(0, 10) if base is not None else rng.uniform(20, 200)
                rr = base.range_rate_mps + rng.normal(0, 0.5) if base is not None else rng.normal(0, 3)
                dets.append({"cpi": c, "pair": p, "rank": k, "excess_range_m": er, "range_rate_mps": rr})
    det = pd.DataFrame(dets)
    trk = []
    for c in range(num_cpi):
        for tid in range(4):
            if rng.random() < 0.35:
                continue
            status = rng.choice(["tentative", "confirmed", "confirmed", "coasted"])
            detection = int(rng.integers(-1, 3)) if status != "coasted" else -1
            trk.append({"cpi": c, "t_s": 0.64 * c, "track": tid, "status": str(status), "x_m": rng.normal(0, 50),
                        "y_m": rng.normal(0, 50), "vx_mps": rng.normal(), "vy_mps": rng.normal(),
                        "nis": rng.choice([np.nan, rng.chisquare(3)]), "detection": detection,
                        "pair": int(rng.integers(0, num_pairs)), "bridged": bool(rng.random() < 0.05)})
    return truth, det, pd.DataFrame(trk)


@pytest.mark.parametrize("seed", range(40))
def test_numpy_joins_give_the_pandas_frames(seed):
    rng = np.random.default_rng(seed)
    truth, det, tracks = random_run(rng)
    if seed % 5 == 0:  # a tracks table whose index is not a range (a filtered, re-sorted one)
        tracks = tracks.sample(frac=1.0, random_state=seed).sort_values(["cpi", "track"], kind="stable")
    if seed % 4 == 1:  # NaNs in the truth: a group's first non-null value is not its first row's
        truth.loc[rng.random(len(truth)) < 0.2, "vz_mps"] = np.nan
    for target in ("uav1", "uav2"):
        tt = truth[truth.target == target]
        tob = target_observable(tt)
        pd.testing.assert_frame_equal(tob, ref_target_observable(tt), check_exact=True)
        t_ref, m_ref = ref_track_verdicts(tt, det, tracks, GATES)
        t_new, m_new = _track_verdicts(tt, det, tracks, GATES)
        pd.testing.assert_frame_equal(t_new, t_ref, check_exact=True)
        assert np.array_equal(m_new, m_ref.to_numpy())
        for coasted in (False, True):
            a = _states_on_target(t_new, m_new, coasted, tob)
            b = ref_states_on_target(t_ref, m_ref, coasted, tob)
            pd.testing.assert_frame_equal(a, b, check_exact=True)
            pd.testing.assert_frame_equal(closest(a), ref_closest(b), check_exact=True)
    for policy in ("unique", "pool"):
        objects = objects_from_truth(truth)
        cand = candidates_on_target(truth, det, track_lives(tracks, policy), GATES)
        pd.testing.assert_frame_equal(clear_mot(objects, cand), ref_clear_mot(objects, cand), check_exact=True)


def test_joins_of_empty_tables_keep_their_shape():
    rng = np.random.default_rng(7)
    truth, det, tracks = random_run(rng, num_cpi=5)
    tt = truth[truth.target == "uav1"]
    pd.testing.assert_frame_equal(target_observable(tt.iloc[:0]), ref_target_observable(tt.iloc[:0]), check_exact=True)
    empty_det = det.iloc[:0]
    t_ref, m_ref = ref_track_verdicts(tt, empty_det, tracks, GATES)
    t_new, m_new = _track_verdicts(tt, empty_det, tracks, GATES)
    pd.testing.assert_frame_equal(t_new, t_ref, check_exact=True)
    assert not t_new.on.any() and t_new["rank"].isna().all()
    objects = objects_from_truth(truth)
    none = pd.DataFrame(columns=["cpi", "target", "identity", "d"])
    pd.testing.assert_frame_equal(clear_mot(objects, none), ref_clear_mot(objects, none), check_exact=True)
    pd.testing.assert_frame_equal(clear_mot(objects.iloc[:0], none), ref_clear_mot(objects.iloc[:0], none),
                                  check_exact=True)


def test_repeated_join_keys_are_refused_not_multiplied():
    rng = np.random.default_rng(11)
    truth, det, tracks = random_run(rng, num_cpi=6)
    both = truth  # two targets: each (cpi, pair) twice, not one target's truth
    with pytest.raises(ValueError, match="several rows share a \\(cpi, pair\\)"):
        _track_verdicts(both, det, tracks, GATES)
    tt = truth[truth.target == "uav1"]
    with pytest.raises(ValueError, match="several rows share a \\(cpi, pair, rank\\)"):
        _track_verdicts(tt, pd.concat([det, det.iloc[:1]]), tracks, GATES)


def test_first_per_group_is_pandas_first_with_nulls_of_every_kind():
    rng = np.random.default_rng(5)
    n = 200
    df = pd.DataFrame({"cpi": np.sort(rng.integers(0, 40, n)), "f": rng.normal(size=n), "i": rng.integers(0, 9, n),
                       "b": rng.random(n) < 0.5, "s": rng.choice(["a", "b", "c"], n).astype(object),
                       "o": [np.arange(3) * k for k in range(n)]})
    df.loc[rng.random(n) < 0.4, "f"] = np.nan
    pd.testing.assert_frame_equal(first_per_group(df, "cpi"), df.groupby("cpi", as_index=False).first(),
                                  check_exact=True)
    df.loc[rng.random(n) < 0.4, "s"] = None  # a null that is not a float NaN: pandas' whole answer
    pd.testing.assert_frame_equal(first_per_group(df, "cpi"), df.groupby("cpi", as_index=False).first(),
                                  check_exact=True)
    one = df.drop_duplicates("cpi")  # one row per group
    pd.testing.assert_frame_equal(first_per_group(one, "cpi"), one.groupby("cpi", as_index=False).first(),
                                  check_exact=True)
