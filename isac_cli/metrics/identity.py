"""Identity metrics invariant to relabelling: IDF1 and CLEAR-MOT identity switches.

The paper (Sec. Track fragmentation) counts identifiers over a fixed pool of three reusable
slots, a lower bound on the number of tracks a transit is split into, and names "identity
switches and IDF1, which are invariant to identifier relabelling" as the sounder basis. This
module computes them from the ``truth`` and ``tracks`` tables; the metric family ``identity``
is the tracker-beyond family's (:mod:`isac_cli.families.tracker_beyond`).

Conventions:

* **Hypotheses** are the tracker's published confirmed states (``status`` confirmed or
  coasted; tentative and coast-bridged rows are not hypotheses). A hypothesis' identity is a
  *track life*: under ``id_policy: unique`` its identifier; under ``pool`` an identifier's rows
  split at every gap of at least one CPI (a pool slot is released at a deletion and can be
  drawn again one CPI later at the earliest: the deleted track is not published in the CPI
  that deletes it, and a slot held during that CPI's filtering is not free), so a reused slot
  is a new identity. Relabelling the identities changes nothing below.
* **Objects** are the targets at their observable CPIs (observable in some pair, the
  continuity denominator), at their ground-plane truth.
* A hypothesis and an object **can match** in a CPI when the hypothesis is associated with the
  target by the continuity rule, decided in measurement space (:func:`candidates_on_target`:
  updated in that CPI by an on-target detection, or coasting after an on-target update), so
  a biased tracker is scored on its identity, not dropped by a position gate (a testbed-like
  -8 m range bias puts the 2-D track ~20 m off in x). :func:`candidates_by_distance` is the
  usual MOT alternative (ground-plane distance at most a threshold); in both, the
  ground-plane distance is the assignment's cost.
* **CLEAR-MOT matching** (Bernardin & Stiefelhagen, EURASIP JIVP 2008; the algorithm of
  ``motmetrics.MOTAccumulator.update``): per CPI an object keeps the hypothesis it was last
  matched to if that one can still match; the rest are paired by the minimum-distance
  assignment; an object paired with a hypothesis other than its last one is an **identity
  switch**. ``target_identities`` is the number of distinct hypotheses an object is ever
  matched to (1 for a transit held by one identifier).
* **IDF1** (Ristani et al., ECCV workshops 2016): the one-to-one assignment of whole object
  trajectories to whole hypothesis trajectories maximising the CPIs in which the pair can
  match, ``IDTP``; ``IDFN = (object CPIs) - IDTP``, ``IDFP = (hypothesis CPIs) - IDTP``,
  ``IDF1 = 2 IDTP / (2 IDTP + IDFP + IDFN)``, ``IDP = IDTP / (IDTP + IDFP)``,
  ``IDR = IDTP / (IDTP + IDFN)``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

from .run_metrics import Gates, group_bounds, on_target_states, target_observable


def track_lives(tracks: pd.DataFrame, id_policy: str = "unique") -> pd.DataFrame:
    """The hypothesis rows (confirmed or coasted, not bridged) with an ``identity`` column.

    ``identity`` is the identifier under ``unique``; under ``pool`` the string
    ``"<id>.<k>"`` of the identifier's k-th run of consecutive CPIs.
    """
    if not len(tracks):
        return tracks.assign(identity=pd.Series([], dtype=object))
    h = tracks[tracks.status.isin(["confirmed", "coasted"]) & ~tracks.bridged.astype(bool)]
    h = h.sort_values(["track", "cpi"], kind="stable")
    if id_policy == "pool":
        gap = h.groupby("track").cpi.diff().fillna(1).to_numpy() > 1
        life = pd.Series(gap.astype(int), index=h.index).groupby(h.track).cumsum()
        ident = h.track.astype(int).astype(str) + "." + life.astype(str)
    else:
        ident = h.track.astype(int)
    return h.assign(identity=ident.to_numpy()).sort_values(["cpi", "track"], kind="stable")


def candidates_by_distance(objects: pd.DataFrame, hyps: pd.DataFrame, max_distance_m: float) -> pd.DataFrame:
    """Pairs that can match by ground-plane distance: rows (cpi, target, identity, d) with ``d <= max``.

    objects : rows (cpi, target, x_m, y_m); hyps : rows (cpi, identity, x_m, y_m).
    """
    j = objects.merge(hyps, on="cpi", suffixes=("_o", "_h"))
    j = j.assign(d=np.hypot(j.x_m_o - j.x_m_h, j.y_m_o - j.y_m_h))
    return j[j.d <= max_distance_m][["cpi", "target", "identity", "d"]].reset_index(drop=True)


def candidates_on_target(truth: pd.DataFrame, det: pd.DataFrame, hyps: pd.DataFrame, gates: Gates) -> pd.DataFrame:
    """Pairs that can match by the continuity rule, decided in measurement space: rows (cpi,
    target, identity, d).

    A hypothesis is associated with a target at an observable CPI when it was updated in that
    CPI by a detection on the target, or is coasting and its latest update was on target
    (:func:`~.run_metrics.on_target_states`, coasted variant); ``d`` is its ground-plane
    distance to the truth. So a biased tracker (a wrong height prior, a range bias) is not
    dropped by a position gate.
    """
    cols = ["cpi", "target", "identity", "d"]
    if not len(hyps):
        return pd.DataFrame(columns=cols)
    codes = {k: i for i, k in enumerate(dict.fromkeys(hyps.identity))}
    back = {i: k for k, i in codes.items()}
    coded = hyps.assign(track=hyps.identity.map(codes).astype(int)).drop(columns=["identity"])
    parts = []
    for target, tt in truth.groupby("target", sort=True):
        s = on_target_states(tt, det, coded, coasted=True, gates=gates)
        if len(s):
            parts.append(pd.DataFrame({"cpi": s.cpi.to_numpy(), "target": target,
                                       "identity": [back[int(k)] for k in s.track], "d": np.hypot(s.dx, s.dy)}))
    if not parts:
        return pd.DataFrame(columns=cols)
    return pd.concat(parts, ignore_index=True).drop_duplicates(["cpi", "target", "identity"])


def _by_cpi(cpi: np.ndarray) -> dict[int, tuple[int, int]]:
    """``{cpi: (start, end)}`` of the rows of each CPI after a stable sort by ``cpi`` (the groups
    ``groupby("cpi")`` forms, in the same within-group order, without a frame per group)."""
    starts, ends = group_bounds(cpi)
    return {int(cpi[a]): (int(a), int(b)) for a, b in zip(starts, ends)}


def clear_mot(objects: pd.DataFrame, candidates: pd.DataFrame) -> pd.DataFrame:
    """CLEAR-MOT matching over CPIs (module docstring).

    objects : rows (cpi, target); candidates : rows (cpi, target, identity, d), the pairs that
    can match and their distance (the assignment's cost). Returns one row per object CPI: cpi,
    target, identity (None when missed), switch (bool).
    """
    last: dict = {}
    out_cpi, out_target, out_ident, out_switch = [], [], [], []
    # numpy columns split by CPI once (a pandas group per CPI cost ~0.3 ms each)
    if len(candidates):
        order = np.argsort(candidates.cpi.to_numpy(), kind="stable")
        c_cpi = candidates.cpi.to_numpy()[order]
        c_target = candidates.target.to_numpy()[order].tolist()
        c_ident = candidates.identity.to_numpy()[order].tolist()
        c_d = candidates.d.to_numpy(float)[order]
        cand_at = _by_cpi(c_cpi)
    else:
        cand_at = {}
    o_order = np.argsort(objects.cpi.to_numpy(), kind="stable")
    o_cpi = objects.cpi.to_numpy()[o_order]
    o_target = objects.target.to_numpy()[o_order].tolist()
    for c, (oa, ob) in _by_cpi(o_cpi).items():
        oids = o_target[oa:ob]
        span = cand_at.get(c)
        hids = list(dict.fromkeys(c_ident[span[0]:span[1]])) if span is not None else []
        d = np.full((len(oids), len(hids)), np.inf)
        if hids:
            oi, hi = {o: k for k, o in enumerate(oids)}, {h: k for k, h in enumerate(hids)}
            for r in range(*span):
                if c_target[r] in oi:
                    d[oi[c_target[r]], hi[c_ident[r]]] = c_d[r]
        ok = np.isfinite(d)
        match: dict = {}
        used_h: set = set()
        for i, o in enumerate(oids):  # 1. carry established matches forward
            if o in last and last[o] in hids:
                j = hids.index(last[o])
                if ok[i, j] and j not in used_h:
                    match[i] = j
                    used_h.add(j)
        rest_i = [i for i in range(len(oids)) if i not in match]
        rest_j = [j for j in range(len(hids)) if j not in used_h]
        switch = set()
        if rest_i and rest_j:  # 2. minimum-distance assignment of the rest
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
            out_cpi.append(c)
            out_target.append(o)
            out_ident.append(ident)
            out_switch.append(i in switch)
    if not out_cpi:  # the frame an empty record list gives (object columns)
        return pd.DataFrame([], columns=["cpi", "target", "identity", "switch"])
    return pd.DataFrame({"cpi": out_cpi, "target": out_target, "identity": out_ident, "switch": out_switch},
                        columns=["cpi", "target", "identity", "switch"])


IDF1_KEYS = ("idtp", "idfp", "idfn", "idf1", "idp", "idr")  # what :func:`idf1` returns, in order


def idf1(objects: pd.DataFrame, hyps: pd.DataFrame, candidates: pd.DataFrame) -> dict[str, float]:
    """IDTP / IDFP / IDFN / IDF1 / IDP / IDR (module docstring).

    objects : rows (cpi, target); hyps : rows (cpi, identity); candidates : as :func:`clear_mot`.
    """
    targets = sorted(objects.target.unique())
    idents = list(dict.fromkeys(hyps.identity)) if len(hyps) else []
    n_obj, n_hyp = len(objects), len(hyps)
    idtp = 0
    if targets and idents and len(candidates):
        m = np.zeros((len(targets), len(idents)))
        ti = {t: k for k, t in enumerate(targets)}
        hi = {h: k for k, h in enumerate(idents)}
        for (t, h), n in candidates.groupby(["target", "identity"]).size().items():
            if t in ti and h in hi:
                m[ti[t], hi[h]] = n
        r, k = linear_sum_assignment(-m)
        idtp = int(m[r, k].sum())
    idfp, idfn = n_hyp - idtp, n_obj - idtp
    den = 2 * idtp + idfp + idfn
    return {"idtp": float(idtp), "idfp": float(idfp), "idfn": float(idfn),
            "idf1": 2 * idtp / den if den else float("nan"),
            "idp": idtp / (idtp + idfp) if idtp + idfp else float("nan"),
            "idr": idtp / (idtp + idfn) if idtp + idfn else float("nan")}


def objects_from_truth(truth: pd.DataFrame) -> pd.DataFrame:
    """One row per (observable CPI, target): cpi, target, x_m, y_m."""
    parts = []
    for target, tt in truth.groupby("target", sort=True):
        tob = target_observable(tt)
        parts.append(tob[tob.observable][["cpi", "x_m", "y_m"]].assign(target=target))
    if not parts:
        return pd.DataFrame(columns=["cpi", "x_m", "y_m", "target"])
    return pd.concat(parts, ignore_index=True).sort_values(["cpi", "target"], kind="stable")


def identity_inputs(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, id_policy: str,
                    gates: Gates = Gates(), max_distance_m: float | None = None):
    """``(objects, hyps, candidates)`` of a run: :func:`objects_from_truth`, :func:`track_lives`
    and the pairs that can match (continuity rule, or ground-plane distance when
    ``max_distance_m`` is given)."""
    objects = objects_from_truth(truth)
    hyps = track_lives(tracks, id_policy)
    if max_distance_m is None:
        cand = candidates_on_target(truth, det, hyps, gates)
    else:
        cand = candidates_by_distance(objects, hyps[["cpi", "identity", "x_m", "y_m"]], max_distance_m)
    return objects, hyps, cand


def identity_metrics(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, id_policy: str,
                     gates: Gates = Gates(), max_distance_m: float | None = None):
    """``(per_target: {target: metrics}, pooled: metrics, matches)`` (module docstring).

    Matching is by the continuity rule (:func:`candidates_on_target`) unless ``max_distance_m``
    is given (ground-plane distance, :func:`candidates_by_distance`). Per target, IDF1 is
    computed against the hypotheses ever matched to that target; pooled, against all of them
    (so clutter tracks count as IDFP there only).
    """
    objects, hyps, cand = identity_inputs(truth, det, tracks, id_policy, gates, max_distance_m)
    matches = clear_mot(objects, cand)
    per, pooled = identity_scores(objects, hyps, cand, matches)
    return per, pooled, matches


def identity_scores(objects: pd.DataFrame, hyps: pd.DataFrame, cand: pd.DataFrame, matches: pd.DataFrame,
                    targets=None) -> tuple[dict, dict]:
    """``(per_target, pooled)`` of :func:`identity_metrics` from its inputs and CLEAR-MOT matches;
    ``targets``: score these (a target never observable gets empty scores), default those matched."""
    hyps = hyps[["cpi", "identity"]]
    groups = dict(list(matches.groupby("target", sort=True)))
    per = {}
    for target in (sorted(groups) if targets is None else targets):
        g = groups.get(target, matches.iloc[:0])
        n = len(g)
        hit = g.identity.notna()
        ids = g.identity[hit]
        per[target] = {"id_switches": float(g.switch.sum()), "target_identities": float(ids.nunique()),
                       "matched_pct": 100.0 * float(hit.mean()) if n else float("nan"),
                       "primary_identity_pct": 100.0 * float(ids.value_counts().iloc[0]) / n if len(ids) else 0.0}
        mine = set(ids)
        per[target].update(idf1(objects[objects.target == target], hyps[hyps.identity.isin(mine)],
                                cand[(cand.target == target) & cand.identity.isin(mine)]))
    pooled = idf1(objects, hyps, cand)
    pooled["id_switches"] = float(matches.switch.sum()) if len(matches) else 0.0
    pooled["target_identities"] = float(np.mean([m["target_identities"] for m in per.values()])) if per else \
        float("nan")
    pooled["track_lives"] = float(hyps.identity.nunique()) if len(hyps) else 0.0
    return per, pooled
