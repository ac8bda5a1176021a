"""Uplink scheduler, outer-loop link adaptation and the run's link trace.

One UE carries a user-plane flow beside its SRS. Every uplink slot of the TDD pattern
(:class:`isac_cli.channel.uplink.UplinkFrame`) the gNB scheduler decides a grant:

* **data grant** when the UE's buffer holds user data: the PRB allocation follows
  ``prb_policy`` - ``full_band`` gives every PRB (``max_prb``, the paper: "Loaded, it allocates
  the full 106 PRBs") at the lowest MCS whose TBS carries the buffer, never above the outer
  loop's MCS; ``buffer`` takes the outer loop's MCS and the fewest PRBs that carry the buffer
  (OpenAirInterface's ``pf_ul`` / ``nr_find_nb_rb``);
* **minimum grant** when no grant was issued for ``min_grant_period_s`` (OpenAirInterface's
  ``ulsch_max_frame_inactivity``, 10 frames): ``min_grant_prb`` PRBs at ``min_grant_mcs``
  (the paper: "Idle, the scheduler sits at MCS 0 on a minimum grant") carrying signalling only.

Each TB carries ``signalling_bits`` of MAC control (a short BSR with its subheader, TS 38.321
clauses 6.1.2 and 6.1.3.1) and up to ``TBS - signalling_bits`` user bits.

**Outer-loop link adaptation** (the classic OLLA of the HARQ feedback, e.g. Blanquez-Casado
et al., "eOLLA: an enhanced outer loop link adaptation for cellular networks", EURASIP JWCN
2016, Sec. 2): the MCS of the outer loop is the highest whose predicted BLER at the measured
per-RE SINRs lowered by the offset ``Delta`` is at most ``bler_target``; each NACK raises
``Delta`` by ``olla_step_db``, each ACK lowers it by ``olla_step_db * t / (1 - t)``, so the
realised BLER converges to the target ``t`` wherever the MCS is channel-limited. ``Delta`` is
frozen while the outer loop already sits at the table's top (ACK) or bottom (NACK) MCS
(anti-windup). The prediction and the decoding outcome use the same abstraction
(:mod:`isac_cli.channel.link_abstraction`): with no model mismatch the loop only tracks the
target.

**Decoding**: each TB succeeds with probability ``1 - BLER`` from the link abstraction at the
grant's true per-RE SINRs (MRC over the gNB array, ideal channel knowledge; thermal noise of
the link budget), drawn from the run's seeded ``harq`` stream. A failed TB's user bits stay at
the head of the buffer and are re-granted (no HARQ soft combining).

Simplifications (stated, not hidden): the gNB knows the buffer at the grant (no BSR delay, no
K2 delay); the PUSCH sees the UE's static channel (the ray-traced direct and ground paths,
time-invariant): the UAV echo is left out of the PUSCH SINR and of its peak - on the flat-LOS
transit it is at most -35.8 dB of the static power (worst CPI), a <= 0.15 dB change of a
~44 dB per-RE SINR (tests/test_link.py checks the bound); PUCCH and UCI are not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
import numpy as np

from ..config import rng_for
from ..constants import SC_PER_PRB
from .link_abstraction import bicm_information, block_error_rate, code_blocks_array, effective_sinr_db
from .uplink import UplinkFrame, max_mcs, mcs_params, tbs_table

KIND_NONE, KIND_MIN_GRANT, KIND_DATA = 0, 1, 2
SLOT_FIELDS = ("cpi", "occasion", "offset", "t_s", "kind", "n_prb", "mcs", "mcs_olla", "qm", "tbs", "n_symbols",
               "n_dmrs_symbols", "sinr_db", "sinr_eff_db", "bler", "ack", "user_bits", "tb_bits", "buffer_bits", "olla_db")


@dataclass
class LinkTrace:
    """Per uplink slot of the run (arrays of equal length, time order) and per-CPI views.

    ``cum_data_cov_mw`` / ``cum_dmrs_cov_mw`` ``[n_prb + 1, rx, rx]``: per-sample spatial
    covariance of the received data / DM-RS symbols of a grant of PRBs ``0 .. n - 1`` at index
    ``n``, in the orthonormal-IFFT units of :func:`isac_cli.channel.srs.waveform_estimates`
    (``sum_k EPRE_k H_k H_k^H / N_FFT``; its diagonal is each element's mean per-sample power).
    """

    slots: dict[str, np.ndarray]
    cum_data_cov_mw: np.ndarray
    cum_dmrs_cov_mw: np.ndarray
    radio_s_per_cpi: float
    n_occ: int
    window: np.ndarray
    _by_cpi: dict = field(default_factory=dict, repr=False)

    def rows(self, c: int) -> np.ndarray:
        if c not in self._by_cpi:
            self._by_cpi[c] = np.flatnonzero(self.slots["cpi"] == c)
        return self._by_cpi[c]

    def cpi_summary(self, c: int) -> dict:
        """Per-CPI link KPIs for ``cpi.parquet`` (``ul_*`` columns)."""
        r = self.rows(c)
        s = {k: v[r] for k, v in self.slots.items()}
        g = s["kind"] != KIND_NONE
        data = s["kind"] == KIND_DATA
        n_g = int(g.sum())
        nan = float("nan")
        return {
            "ul_radio_s": self.radio_s_per_cpi,
            "ul_slots": float(len(r)),
            "ul_grants": float(n_g),
            "ul_data_grants": float(data.sum()),
            "ul_mcs_mean": float(s["mcs"][g].mean()) if n_g else nan,
            "ul_prb_mean": float(s["n_prb"][g].mean()) if n_g else nan,
            "ul_prb_per_slot": float(s["n_prb"].mean()) if len(r) else nan,
            "ul_tb_errors": float((g & ~s["ack"]).sum()),
            "ul_bler_mean": float(s["bler"][g].mean()) if n_g else nan,
            "ul_sinr_db": float(s["sinr_db"][g].mean()) if n_g else nan,
            "ul_sinr_eff_db": float(np.nanmean(s["sinr_eff_db"][g])) if n_g and np.isfinite(s["sinr_eff_db"][g]).any()
            else nan,
            "ul_user_bits": float(s["user_bits"].sum()),
            "ul_tb_bits": float(s["tb_bits"].sum()),
            "ul_buffer_bits": float(s["buffer_bits"][-1]) if len(r) else nan,
            "ul_olla_db": float(s["olla_db"][-1]) if len(r) else nan,
        }

    def window_groups(self, c: int, noise_mw: float, fft_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What the output stage sees of CPI ``c`` besides the SRS symbols, per occasion window.

        Returns ``cov [occ, G, rx, rx]`` (per-sample spatial covariance: signal + thermal noise),
        ``n_samples [occ, G]`` and ``coherent [G]``: per uplink slot of the window its data
        symbols and its DM-RS symbols (the UE's signal: coherent across the array), and one
        group of the window's uplink symbols without PUSCH or SRS (noise only). Independent
        samples per symbol: ``N_FFT`` for a data symbol (the cyclic prefix repeats its tail),
        ``N_FFT / 2`` for a DM-RS symbol (comb 2: its signal repeats every ``N_FFT / 2``).
        """
        r = self.rows(c)
        n_w = len(self.window)
        rx = self.cum_data_cov_mw.shape[1]
        kind = self.slots["kind"][r].reshape(self.n_occ, n_w)
        n_sym = self.slots["n_symbols"][r].reshape(self.n_occ, n_w)
        n_dmrs = self.slots["n_dmrs_symbols"][r].reshape(self.n_occ, n_w)
        granted = kind != KIND_NONE
        eye = noise_mw * np.eye(rx)
        cov = np.zeros((self.n_occ, 2 * n_w + 1, rx, rx), complex)
        ns = np.zeros((self.n_occ, 2 * n_w + 1))
        n_prb = self.slots["n_prb"][r]
        cov[:, 0:2 * n_w:2] = self.cum_data_cov_mw[n_prb].reshape(self.n_occ, n_w, rx, rx) + eye
        cov[:, 1:2 * n_w:2] = self.cum_dmrs_cov_mw[n_prb].reshape(self.n_occ, n_w, rx, rx) + eye
        ns[:, 0:2 * n_w:2] = np.where(granted, n_sym - n_dmrs, 0) * fft_size
        ns[:, 1:2 * n_w:2] = np.where(granted, n_dmrs, 0) * (fft_size // 2)
        # uplink symbols of the window without PUSCH; the SRS symbol is generated exactly
        idle = (14 - np.where(granted, n_sym, 0) - (self.window == 0)[None]).sum(axis=1)
        cov[:, -1] = eye
        ns[:, -1] = idle * fft_size
        coherent = np.ones(2 * n_w + 1, bool)
        coherent[-1] = False
        return cov, ns, coherent


class UplinkScheduler:
    """Scheduler + outer loop + decoding over a run (see module docstring).

    Parameters
    ----------
    cfg : :class:`isac_cli.config.UplinkConfig`
    frame : the slot structure
    num_prb : carrier PRBs; epre_mw : EPRE of a PUSCH data RE (DM-RS REs carry twice it)
    noise_sc_mw : thermal noise per subcarrier; fft_size : OFDM size (per-sample power units)
    """

    def __init__(self, cfg, frame: UplinkFrame, num_prb: int, epre_mw: float, noise_sc_mw: float, fft_size: int):
        self.cfg, self.frame = cfg, frame
        self.num_prb = num_prb
        self.max_prb = cfg.max_prb or num_prb
        if not 1 <= cfg.min_grant_prb <= self.max_prb <= num_prb:
            raise ValueError(f"min_grant_prb {cfg.min_grant_prb} / max_prb {self.max_prb} outside 1..{num_prb}")
        self.epre_mw, self.noise_sc_mw, self.fft_size = epre_mw, noise_sc_mw, fft_size
        self.table = cfg.mcs_table
        self.top = max_mcs(self.table)
        if not 0 <= cfg.min_grant_mcs <= self.top:
            raise ValueError(f"min_grant_mcs {cfg.min_grant_mcs} outside table {self.table!r}")
        self.qm = np.array([mcs_params(self.table, m)[0] for m in range(self.top + 1)])
        self.rate = np.array([mcs_params(self.table, m)[1] for m in range(self.top + 1)])
        self.qms = sorted(set(self.qm.tolist()))
        self.window = frame.window_slots
        self.sym = {o: frame.pusch_symbols(int(o)) for o in self.window}

    # per (n_symbols): TBS[m, n], code blocks C[m, n], K'[m, n], data REs per PRB
    def _tables(self, n_sym: int):
        key = ("tables", n_sym)
        if key not in self.__dict__:
            ndmrs = self.frame.dmrs_re_per_prb(n_sym)
            tbs = tbs_table(self.table, self.num_prb, n_sym, ndmrs)
            c, k = code_blocks_array(tbs, self.rate[:, None])
            re_per_prb = SC_PER_PRB * n_sym - ndmrs
            self.__dict__[key] = (tbs, c, k, re_per_prb, len(self.frame.dmrs_symbols(n_sym)))
        return self.__dict__[key]

    def run(self, channel: np.ndarray, num_cpi: int, n_occ: int, seed: int) -> LinkTrace:
        """Simulate every uplink slot of ``num_cpi`` CPIs of ``n_occ`` SRS periods.

        channel : ``H [rx, 12 num_prb]``, the flow UE's static channel per gNB element and
        subcarrier (the UAV echo is left out of the PUSCH: module docstring).
        """
        cfg, fr = self.cfg, self.frame
        t_target = cfg.bler_target
        down = cfg.olla_step_db * t_target / (1 - t_target)
        period_slots = fr.slots_per_period
        rate_bps = cfg.offered_rate_mbps * 1e6
        pkt = cfg.packet_bytes * 8
        dt_pkt = pkt / rate_bps if rate_bps > 0 else math.inf
        sig_bits = cfg.signalling_bits
        n_rx = channel.shape[0]
        nb = self.max_prb * SC_PER_PRB
        # per-RE MRC SINR (ideal channel knowledge, thermal noise) and per-PRB prefix sums
        gamma = self.epre_mw * np.sum(np.abs(channel) ** 2, axis=0) / self.noise_sc_mw  # [sc]
        gamma_db = 10 * np.log10(np.maximum(gamma, 1e-30))
        cum_gamma = np.concatenate([[0.0], np.cumsum(gamma)])
        cum_info = {}
        for q in self.qms:
            i, v = bicm_information(q, gamma_db)
            cum_info[q] = (np.concatenate([[0.0], np.cumsum(i)]), np.concatenate([[0.0], np.cumsum(v)]))
        hp = channel.reshape(n_rx, self.num_prb, SC_PER_PRB)
        zero = np.zeros((1, n_rx, n_rx), complex)
        cum_rd = self.epre_mw / self.fft_size * np.concatenate(
            [zero, np.cumsum(np.einsum("apk,bpk->pab", hp, hp.conj()), 0)])
        cum_rm = 2 * self.epre_mw / self.fft_size * np.concatenate(
            [zero, np.cumsum(np.einsum("apk,bpk->pab", hp[..., 0::2], hp[..., 0::2].conj()), 0)])
        grant_cache: dict = {}  # (m, n_prb, n_sym) -> (tbs, bler, sinr_db, sinr_eff_db)
        olla_cache: dict = {}  # (olla, n_sym) -> outer-loop MCS

        def grant(m: int, n_prb: int, n_sym: int):
            key = (m, n_prb, n_sym)
            if key not in grant_cache:
                tbs_t, c_t, k_t, re_prb, _ = self._tables(n_sym)
                q = int(self.qm[m])
                ci, cv = cum_info[q]
                n_sc = n_prb * SC_PER_PRB
                mi, dv = ci[n_sc] / n_sc, cv[n_sc] / n_sc
                bler = float(block_error_rate(mi, dv, re_prb * n_prb * q, c_t[m, n_prb], k_t[m, n_prb]))
                grant_cache[key] = (int(tbs_t[m, n_prb]), bler, float(10 * np.log10(cum_gamma[n_sc] / n_sc)),
                                    effective_sinr_db(q, mi) if mi < 1 - 1e-9 else float("nan"))
            return grant_cache[key]

        def olla_mcs(n_sym: int) -> int:
            key = (round(olla, 9), n_sym)
            if key not in olla_cache:
                tbs_t, c_t, k_t, re_prb, _ = self._tables(n_sym)
                if olla == 0.0:
                    info = {q: (ci[nb] / nb, cv[nb] / nb) for q, (ci, cv) in cum_info.items()}
                else:
                    info = {q: tuple(a.mean() for a in bicm_information(q, gamma_db[:nb] - olla)) for q in self.qms}
                olla_cache[key] = self._olla_mcs(info, tbs_t[:, self.max_prb], c_t[:, self.max_prb],
                                                 k_t[:, self.max_prb], re_prb * self.max_prb)
            return olla_cache[key]

        n_w = len(self.window)
        n_slots = num_cpi * n_occ * n_w
        rec = {k: np.zeros(n_slots, float if k in ("t_s", "sinr_db", "sinr_eff_db", "bler", "olla_db") else
                           (bool if k == "ack" else np.int64)) for k in SLOT_FIELDS}
        buffer = 0
        arrived_pkts = 0
        last_grant = -math.inf
        olla = 0.0
        i = 0
        for c in range(num_cpi):
            u = rng_for(seed, "channel", "harq", c).random((n_occ, n_w))
            for l in range(n_occ):
                for j, off in enumerate(self.window):
                    t = ((c * n_occ + l) * period_slots + fr.srs_slot_index + int(off)) * fr.slot_s
                    if rate_bps > 0:
                        k_now = math.floor(t / dt_pkt + 1e-9) + 1
                        buffer += (k_now - arrived_pkts) * pkt
                        arrived_pkts = k_now
                    n_sym = self.sym[off]
                    tbs_t, _, _, _, n_dmrs_sym = self._tables(n_sym)
                    kind, n_prb, m, m_olla = KIND_NONE, 0, 0, -1
                    if buffer > 0:
                        kind = KIND_DATA
                        m_olla = olla_mcs(n_sym)
                        need = buffer + sig_bits
                        if cfg.prb_policy == "full_band":
                            n_prb = self.max_prb
                            ok = np.flatnonzero(tbs_t[:, n_prb] >= need)
                            m = min(m_olla, int(ok[0])) if len(ok) else m_olla
                        else:
                            m = m_olla
                            ok = np.flatnonzero(tbs_t[m, cfg.min_grant_prb:self.max_prb + 1] >= need)
                            n_prb = cfg.min_grant_prb + int(ok[0]) if len(ok) else self.max_prb
                    elif t - last_grant >= cfg.min_grant_period_s - 1e-9:
                        kind, n_prb, m = KIND_MIN_GRANT, cfg.min_grant_prb, cfg.min_grant_mcs
                    r = {"cpi": c, "occasion": l, "offset": int(off), "t_s": t, "kind": kind, "n_prb": n_prb,
                         "mcs": m, "mcs_olla": m_olla, "n_symbols": n_sym, "n_dmrs_symbols": n_dmrs_sym,
                         "buffer_bits": buffer, "olla_db": olla, "sinr_db": np.nan, "sinr_eff_db": np.nan,
                         "bler": np.nan}
                    if kind != KIND_NONE:
                        last_grant = t
                        tbs, bler, sinr, sinr_eff = grant(m, n_prb, n_sym)
                        ack = bool(u[l, j] >= bler)
                        user = min(buffer, tbs - sig_bits) if ack else 0
                        buffer -= user
                        if kind == KIND_DATA:
                            if ack and m_olla < self.top:
                                olla -= down
                            elif not ack and m_olla > 0:
                                olla += cfg.olla_step_db
                        r.update(qm=int(self.qm[m]), tbs=tbs, bler=bler, ack=ack, user_bits=user,
                                 tb_bits=tbs if ack else 0, sinr_db=sinr, sinr_eff_db=sinr_eff, buffer_bits=buffer,
                                 olla_db=olla)
                    for k_, v_ in r.items():
                        rec[k_][i] = v_
                    i += 1
        return LinkTrace(rec, cum_rd, cum_rm, n_occ * fr.srs_period_s, n_occ, self.window)

    def _olla_mcs(self, info: dict, tbs: np.ndarray, n_blocks: np.ndarray, block_bits: np.ndarray, n_re: int) -> int:
        """Highest MCS whose predicted BLER meets the target; ``info``: per modulation order the
        mean information and dispersion per coded bit at the SINRs lowered by the offset."""
        mi = np.array([info[q][0] for q in self.qm])
        dv = np.array([info[q][1] for q in self.qm])
        bler = block_error_rate(mi, dv, n_re * self.qm, n_blocks, block_bits)
        ok = np.flatnonzero(bler <= self.cfg.bler_target)
        return int(ok[-1]) if len(ok) else 0
