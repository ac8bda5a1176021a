"""The channel stage: scene + trajectories + radio -> what the gNB receives of each CPI.

``ChannelEmulator.cpi(c, seed)`` returns, for CPI ``c``, one received SRS per bistatic pair --
at estimate fidelity the LS estimate's statistics ``H : complex64 [rx, tx, occasion, tone]``, at
waveform fidelity the demodulated resource grid (:class:`~isac_cli.channel.srs.SrsGrid`) that
the gNB's comb least squares (:func:`isac_cli.phy.preprocess.srs_estimate`) estimates -- plus
per-CPI diagnostics. Geometry (static paths,
echo delays and gains per occasion) is deterministic given scene and trajectories; only the
noise and CFO phases draw on the run seed.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..config import Numerology, OutputStageConfig, ScenarioConfig, TargetConfig, rng_for
from ..constants import ECHO_SHARE_BYTES, ECHO_SHARE_SCENARIOS, SPEED_OF_LIGHT
from ..geometry import ArrayGeometry, BistaticPair, element_positions, rotate_yaw
from . import impairments
from .kinematics import make_trajectories
from .link_budget import rcs_for_echo_power_dbsm, sphere_rcs_m2, thermal_noise_dbm, wavelength_m
from .scene import Scene
from .scheduler import UplinkScheduler
from ..phy.preprocess import comb_ls
from .srs import (OutputStage, SrsSamples, channel_on_tones, demodulate, srs_sequence, srs_subcarriers, tone_offsets_hz,
                  waveform_samples)
from .tracer import TRACERS, truncate_static
from .uplink import UplinkFrame, array_peak, gaussian_clip_count, pusch_grid


def target_rcs_m2(t: TargetConfig) -> float:
    if t.rcs.kind == "explicit":
        return float(10 ** (t.rcs.rcs_dbsm / 10))
    return sphere_rcs_m2(t.rcs.radius_m, t.rcs.scattering_coefficient)


#: precision of the SRS channel the stage synthesises (static part, echoes, impairments): the
#: estimates it hands on are complex64, so double precision inside bought digits the output drops
#: (relative rounding ~1e-7 against thermal noise tens of dB above it); the per-path phases are
#: still formed in double precision (:func:`~isac_cli.channel.srs.channel_on_tones`)
SRS_CHANNEL_DTYPE = np.complex64


class _EchoShare:
    """The echoes a process keeps: per scenario key (most recent last), ``{(cpi, pair, target):
    read-only complex64 [rx, tx, occasion, tone]}``; at most :data:`ECHO_SHARE_SCENARIOS`
    scenarios and ``ECHO_SHARE_BYTES`` in all, the least recently used scenario dropped first
    when either bound is reached. Every entry is stored under the key of the emulator that
    computed it, under a lock (threads of one Dask worker)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.clear()

    def clear(self) -> None:
        self.by_key: OrderedDict = OrderedDict()
        self.bytes = 0

    def get(self, key, index):
        with self.lock:
            entries = self.by_key.get(key)
            if entries is None:
                return None
            self.by_key.move_to_end(key)
            return entries.get(index)

    def put(self, key, index, echo: np.ndarray) -> None:
        with self.lock:
            self.by_key.setdefault(key, {})
            self.by_key.move_to_end(key)
            # the least recently used scenarios go first: past the count, and over the byte bound
            # (a pool worker's earlier configurations make room for the current one)
            while len(self.by_key) > 1 and (len(self.by_key) > ECHO_SHARE_SCENARIOS
                                            or self.bytes + echo.nbytes > ECHO_SHARE_BYTES):
                _, old = self.by_key.popitem(last=False)
                self.bytes -= sum(a.nbytes for a in old.values())
            if index not in self.by_key[key] and self.bytes + echo.nbytes <= ECHO_SHARE_BYTES:
                self.by_key[key][index] = echo
                self.bytes += echo.nbytes


_SHARED = _EchoShare()


@dataclass
class PairChannel:
    """Static, per-pair quantities: arrays, kept static paths, tones, sequence."""

    pair: BistaticPair
    tx: ArrayGeometry
    subcarriers: np.ndarray
    tone_hz: np.ndarray
    sequence: np.ndarray
    ref_delay_s: float
    h_static: np.ndarray  # [rx, tx, tone]
    audit: dict


@dataclass(frozen=True)
class CpiFront:
    """One CPI of a channel up to the gNB's output stage (:meth:`ChannelEmulator.front`).

    h_true : per pair, complex [rx, tx, occasion, tone], the impaired true channel
    estimates : estimate fidelity: per pair, complex64 [rx, tx, occasion, tone]
    samples : waveform fidelity: the noisy uplink samples of the SRS
    uplink : loaded link: ``(cov, n_samples, peaks)`` of the PUSCH symbols the output stage sees
    (:meth:`isac_cli.channel.scheduler.LinkTrace.window_groups`; ``peaks [occ, G]``)
    """

    c: int
    seed: int
    h_true: list
    estimates: list | None = None
    samples: SrsSamples | None = None
    uplink: tuple | None = None


class ChannelEmulator:
    """Channel stage of one run configuration (see module docstring)."""

    def __init__(self, cfg: ScenarioConfig, scene: Scene, share_echoes: bool = False):
        if not isinstance(cfg, ScenarioConfig):
            raise TypeError(f"ChannelEmulator takes a ScenarioConfig, got {type(cfg).__name__}")
        if type(cfg) is not ScenarioConfig:  # a RunConfig: keep only the channel's slice
            cfg = cfg.scenario()
        if cfg.cells:
            raise ValueError("ChannelEmulator emulates one cell; build one per cell from cfg.cell_scenarios()")
        self.cfg = cfg
        self.share_echoes = bool(share_echoes)
        self.numerology = Numerology(cfg.radio, cfg.srs)
        self.scene = scene
        r = cfg.radio
        self.carrier_hz = r.carrier_hz
        self.lam = wavelength_m(r.carrier_hz)
        a = cfg.gnb.array
        self.yaw_rad = float(np.radians(cfg.gnb.yaw_deg))
        self.rx = ArrayGeometry(np.array(cfg.gnb.position_m, float),
                                rotate_yaw(element_positions(a.num_rows, a.num_cols, a.spacing_wavelengths * self.lam,
                                                             "y"), self.yaw_rad),
                                a.num_rows, a.num_cols)
        self.tracer = TRACERS.get(cfg.channel.tracer)(scene, r.carrier_hz)
        self.t_srs = cfg.srs.period_s
        self.n_occ = cfg.srs.num_occasions
        self.t_cpi = self.t_srs * self.n_occ
        self.trajectories = make_trajectories(cfg.targets)
        self.rcs_m2 = [target_rcs_m2(t) for t in cfg.targets]
        if cfg.resolved_num_cpi is None:
            raise ValueError("num_cpi must be given when there are no targets")
        self.num_cpi = int(cfg.resolved_num_cpi)
        # Link budget: per-tone transmit power and per-subcarrier thermal noise.
        n_sc_total = self.numerology.num_subcarriers
        noise_dbm = thermal_noise_dbm(r.noise_bandwidth_hz, r.gnb_noise_figure_db) + r.interference_margin_db
        self.noise_dbm = noise_dbm
        self.noise_sc_mw = 10 ** (noise_dbm / 10) / n_sc_total
        self.pairs: list[PairChannel] = []
        for ue in cfg.ues:
            self.pairs.append(self._make_pair(ue))

    def _make_pair(self, ue) -> PairChannel:
        cfg = self.cfg
        tx = ArrayGeometry(np.array(ue.position_m, float),
                           element_positions(1, ue.num_tx_ports, 0.5 * self.lam, "x"), 1, ue.num_tx_ports)
        pair = BistaticPair(self.rx.centre_m, tx.centre_m, self.yaw_rad)
        sc = srs_subcarriers(cfg.srs.num_tones, cfg.srs.comb, ue.comb_offset, cfg.radio.num_prb)
        tone_hz = tone_offsets_hz(sc, cfg.radio.scs_hz, cfg.radio.num_prb)
        seq = srs_sequence(cfg.srs.num_tones, cfg.srs.sequence_group, ue.cyclic_shift, cfg.srs.comb)
        paths = self.tracer.static_paths(tx.positions_m, self.rx.positions_m, tx.centre_m, self.rx.centre_m)
        # Uplink timing: the direct path's arrival (else the earliest static tap) at the centres.
        ref = np.linalg.norm(tx.centre_m - self.rx.centre_m) / SPEED_OF_LIGHT
        if "direct" not in paths.kind and paths.num_paths:
            ref = float(np.min(paths.delay_s.mean(axis=(1, 2))))
        ref += self.cfg.impairments.timing_offset_s  # the gNB's timing reference error
        kept, audit = truncate_static(paths, self.cfg.channel.num_static_taps)
        if kept.num_paths:
            h_static = channel_on_tones(kept.delay_s, kept.gain, self.carrier_hz, tone_hz, ref, SRS_CHANNEL_DTYPE)
            loss_db = self.cfg.impairments.static_return_loss_db
            if loss_db:  # candidate mechanism cand_capture (impairments module docstring)
                h_static *= 10 ** (-loss_db / 20)
        else:
            h_static = np.zeros((self.rx.num_elements, tx.num_elements, len(tone_hz)), SRS_CHANNEL_DTYPE)
        audit["static_taps_kept"] = ",".join(kept.kind)
        return PairChannel(pair, tx, sc, tone_hz, seq, ref, h_static, audit)

    # -- time base --------------------------------------------------------------------------
    def occasion_times(self, c: int) -> np.ndarray:
        """SRS occasion times of CPI ``c`` [s], ``[num_occasions]``."""
        return c * self.t_cpi + np.arange(self.n_occ) * self.t_srs

    def cpi_centre(self, c) -> np.ndarray:
        return np.asarray(c) * self.t_cpi + (self.n_occ - 1) * self.t_srs / 2

    @property
    def tone_power_mw(self) -> float:
        r = self.cfg.radio
        return 10 ** (r.ue_tx_power_dbm / 10) / self.cfg.srs.num_tones

    def tone_noise_var(self, num_tx_ports: int = 1) -> float:
        """Variance of the LS-estimate noise per tone in channel-gain units."""
        return self.noise_sc_mw / (self.tone_power_mw / num_tx_ports)

    # -- per CPI ----------------------------------------------------------------------------
    def true_channel(self, c: int, seed: int | None = None) -> list[np.ndarray]:
        """Noise-free channel per pair ``[rx, tx, occ, tone]``; with ``seed``, each echo carries
        its diffuse speckle (``impairments.echo_diffuse_fraction``, a no-op at 0)."""
        f_diffuse = self.cfg.impairments.echo_diffuse_fraction
        hs = []
        for k, pc in enumerate(self.pairs):
            static = pc.h_static[:, :, None, :]  # [rx, tx, 1, tone], the same at every occasion
            h = None
            for j in range(len(self.trajectories)):
                if f_diffuse > 0 and seed is not None:  # the speckle draws on the seed: this run's own
                    he = self._echo(c, k, j, lambda g: g * impairments.echo_speckle(
                        f_diffuse, seed, k, j, c, g.shape, self.cfg.impairments.echo_speckle_period))
                else:
                    he = self.echo_on_tones(c, k, j)
                if h is None:  # static + first echo, out of place (no broadcast copy of the static part)
                    h = np.add(static, he)
                else:
                    h += he
            if h is None:
                h = np.broadcast_to(static, (*static.shape[:2], self.n_occ, static.shape[3])).copy()
            hs.append(h)
        return hs

    def _echo(self, c: int, k: int, j: int, speckle=None) -> np.ndarray:
        """Echo of target ``j`` on pair ``k``'s tones in CPI ``c``, ``complex64 [rx, tx, occasion,
        tone]`` (``speckle``: a function of the tap gains ``[occ, rx, tx]`` that returns them
        speckled)."""
        pc = self.pairs[k]
        pos, _ = self.trajectories[j].state(self.occasion_times(c))
        e = self.tracer.echo_paths(pc.tx.positions_m, self.rx.positions_m, pc.tx.centre_m, self.rx.centre_m, pos,
                                   self.rcs_m2[j])
        gain = e.gain if speckle is None else speckle(e.gain)
        # echo arrays [occ, rx, tx] -> [rx, tx, occ, tone]
        return channel_on_tones(e.delay_s.transpose(1, 2, 0)[None], gain.transpose(1, 2, 0)[None], self.carrier_hz,
                                pc.tone_hz, pc.ref_delay_s, SRS_CHANNEL_DTYPE)

    @cached_property
    def _share_key(self) -> tuple[str, str]:
        return self.cfg.model_dump_json(), self.scene.model_dump_json()

    def echo_on_tones(self, c: int, k: int, j: int) -> np.ndarray:
        """The noise-free echo of target ``j`` on pair ``k``'s tones in CPI ``c``: ``complex64
        [rx, tx, occasion, tone]``, read-only when shared.

        It is a function of the scenario and the scene alone (DESIGN.md: the channel trace is
        shared across seeds), so with ``share_echoes`` the emulator keeps it for the next run of
        the same scenario in this process -- a campaign's seeds, one after another -- up to
        ``ECHO_SHARE_BYTES`` (the same numbers either way: computing it is deterministic).
        """
        if not self.share_echoes:
            return self._echo(c, k, j)
        he = _SHARED.get(self._share_key, (c, k, j))
        if he is None:
            he = np.ascontiguousarray(self._echo(c, k, j))  # its own buffer: the bytes kept are those counted
            he.flags.writeable = False
            _SHARED.put(self._share_key, (c, k, j), he)
        return he

    def dropped(self, c: int, seed: int) -> bool:
        """Whether CPI ``c`` is lost whole (impairments.cpi_drop_probability)."""
        p = self.cfg.impairments.cpi_drop_probability
        return bool(p > 0 and rng_for(seed, "channel", "dropout", c).random() < p)

    def cpi(self, c: int, seed: int) -> tuple[list, dict]:
        """What the gNB receives of CPI ``c`` per pair, and the CPI's channel diagnostics:
        :meth:`finish` of :meth:`front`.

        At estimate fidelity: the LS estimate's statistics, ``H : complex64 [rx, tx, occasion,
        tone]`` (the true channel plus the estimate's noise); at waveform fidelity: the received
        grid (:class:`~isac_cli.channel.srs.SrsGrid`). The gNB's
        :func:`~isac_cli.phy.preprocess.srs_estimate` turns either into ``H``.
        """
        return self.finish(self.front(c, seed))

    def front(self, c: int, seed: int) -> CpiFront:
        """CPI ``c`` up to the output stage: the impaired true channel per pair, then at estimate
        fidelity the LS estimates, at waveform fidelity the noisy uplink samples and the peaks of
        the PUSCH symbols the AGC sees. Reads nothing of ``channel.output_stage``, so runs that
        differ only there (and in sensing) share it (:func:`isac_cli.campaign.stages.channel_key`)."""
        cfg = self.cfg
        h_true = self.true_channel(c, seed)
        t = self.occasion_times(c)
        if cfg.impairments.cfo_hz or cfg.impairments.cfo_random_phase:
            cfo_rng = rng_for(seed, "channel", "cfo", c)
        for k, h in enumerate(h_true):  # in place: h is this CPI's own array
            phase = None
            if cfg.impairments.cfo_hz or cfg.impairments.cfo_random_phase:
                phase = 2 * np.pi * cfg.impairments.cfo_hz * (t - t[0])
                if cfg.impairments.cfo_random_phase:
                    phase = phase + cfo_rng.uniform(0, 2 * np.pi)
            # the CFO's phase with the timing jitter/drift, phase noise and residual-CFO walk in
            # one product, then the chain mismatch (each a no-op when off)
            impairments.impair(h, cfg.impairments, seed, k, c, t, self.t_srs, self.pairs[k].tone_hz, phase)
            if cfg.impairments.rx_phase_offsets_deg is not None:
                rx_ph = np.exp(1j * np.radians(np.asarray(cfg.impairments.rx_phase_offsets_deg)))
                h *= rx_ph.astype(h.dtype)[:, None, None, None]
        if cfg.channel.fidelity == "estimate":
            out = []
            for k, (pc, h) in enumerate(zip(self.pairs, h_true)):
                rng = rng_for(seed, "channel", f"noise{k}", c)
                s = np.sqrt(self.tone_noise_var(pc.tx.num_elements) / 2)
                # H + s (a + j b), a and b in that order, each component summed in double precision
                # and rounded to complex64 (the sums on contiguous buffers: a strided mixed-precision
                # add is the slower loop)
                est = np.empty(h.shape, np.complex64)
                a = rng.standard_normal(h.shape)
                np.multiply(a, s, out=a)
                a += h.real
                est.real = a
                rng.standard_normal(h.shape, out=a)
                np.multiply(a, s, out=a)
                a += h.imag
                est.imag = a
                out.append(est)
            return CpiFront(c, seed, h_true, estimates=out)
        if any(pc.tx.num_elements != 1 for pc in self.pairs):
            raise ValueError("waveform fidelity supports one SRS port per UE")
        # SRS symbols generated exactly; the PUSCH symbols of the same stretch of the uplink stream
        # reach the output stage through their peak law (or generated, ``pusch_samples: exact``)
        num = self.numerology
        uplink = None
        if cfg.channel.uplink is not None:
            cov, n_samples, coherent = self.link_trace(seed).window_groups(c, self.noise_sc_mw, num.fft_size)
            if cfg.channel.uplink.pusch_samples == "exact":
                peaks = self._exact_window_peaks(c, seed).max(axis=-1)  # [occ, G]
            else:
                peaks = array_peak(rng_for(seed, "channel", "pusch_peak", c), cov, n_samples, coherent)
            uplink = (cov, n_samples, peaks)
        samples = waveform_samples(
            [h[:, 0] for h in h_true], [pc.sequence for pc in self.pairs], [pc.subcarriers for pc in self.pairs],
            self.tone_power_mw, self.noise_sc_mw, rng_for(seed, "channel", "noise", c),
            fft_size=num.fft_size, cp_len=num.cp_length, num_prb=cfg.radio.num_prb)
        return CpiFront(c, seed, h_true, samples=samples, uplink=uplink)

    def finish(self, front: CpiFront, output_stage: OutputStageConfig | None = None) -> tuple[list, dict]:
        """What the gNB receives of ``front``'s CPI behind ``output_stage`` (default: this
        scenario's ``channel.output_stage``; at estimate fidelity there is none), and the CPI's
        diagnostics. ``front`` is read, never written: each output stage of one channel finishes
        it in turn (the gNB's own copy of the estimates is the caller's to make)."""
        cfg = self.cfg
        if cfg.channel.fidelity == "estimate":
            out, gain_db, clipped = front.estimates, 0.0, 0
        else:
            out, wdiag, pair_diag = self._waveform_finish(
                front, cfg.channel.output_stage if output_stage is None else output_stage)
            gain_db, clipped = wdiag.pop("output_gain_db"), wdiag.pop("clipped_samples")
        diag = {"cpi": {"output_gain_db": gain_db, "clipped_samples": clipped}, "pairs": self.pair_diagnostics}
        if cfg.channel.fidelity != "estimate":
            diag["cpi"].update(wdiag)
            diag["pairs"] = pair_diag
        if cfg.channel.uplink is not None:
            diag["cpi"].update(self.link_trace(front.seed).cpi_summary(front.c))
        return out, diag

    # -- waveform level and the loaded link (channel.fidelity: waveform, channel.uplink) --------
    def _waveform_finish(self, front: CpiFront, os_: OutputStageConfig):
        """The output stage and OFDM demodulation of the front's samples. Returns the received
        grids (one :class:`~isac_cli.channel.srs.SrsGrid` per pair: the gNB estimates them), the
        per-CPI output-stage diagnostics and per-pair diagnostics with the estimate's effective SNR."""
        cfg, c, seed = self.cfg, front.c, front.seed
        st = OutputStage(os_.kind, os_.headroom_db, os_.gain_db, os_.bits)
        other = None if front.uplink is None else front.uplink[2].max(axis=1)  # [occ]
        grids, res = demodulate(front.samples, st, other)
        d = {"output_gain_db": res.gain_db, "clipped_samples": res.clipped, "clipped_srs_samples": res.clipped,
             "quant_noise_rel_db": float(10 * np.log10(res.quant_noise_mw / self.noise_sc_mw))
             if res.quant_noise_mw > 0 else float("-inf")}
        if other is not None:
            cov, n_samples, peaks = front.uplink
            d["pusch_peak_over_srs_db"] = float(20 * np.log10(np.max(other) / np.max(res.peak)))
            if st.kind != "none":
                lim = (st.full_scale + 0.5) / res.gain[:, None, None]  # [occ, 1, 1]
                # beyond the peak itself, components past full scale from each element's marginal law
                power = np.real(np.diagonal(cov, axis1=-2, axis2=-1))  # [occ, G, rx]
                n_clip = gaussian_clip_count(rng_for(seed, "channel", "pusch_clip", c), power, n_samples[..., None],
                                             peaks[..., None], lim) if cfg.channel.uplink.pusch_samples == "model" else 0
                d["clipped_samples"] = int(res.clipped + np.sum(n_clip))
        pair_diag = []
        for k, (pc, h, g) in enumerate(zip(self.pairs, front.h_true, grids)):
            # the effective SNR of the comb-LS estimate the gNB will form (its own function, full precision)
            e = comb_ls(g.grid, g.reference, g.bins)
            sig = float(np.mean(np.abs(h[:, 0]) ** 2, dtype=np.float64))
            err = float(np.mean(np.abs(e - h[:, 0]) ** 2))
            pd_ = dict(self.pair_diagnostics[k])
            pd_["srs_snr_eff_db"] = float(10 * np.log10(sig / err)) if err > 0 else float("inf")
            pd_["srs_snr_thermal_db"] = float(10 * np.log10(sig / self.tone_noise_var(pc.tx.num_elements)))
            pair_diag.append(pd_)
        return grids, d, pair_diag

    @cached_property
    def uplink_frame(self):
        """Slot structure of the loaded link (:class:`isac_cli.channel.uplink.UplinkFrame`)."""
        ul = self.cfg.channel.uplink
        return UplinkFrame(ul.tdd_pattern, self.cfg.radio.scs_hz, self.t_srs, ul.srs_slot, ul.srs_symbol,
                           ul.dmrs_additional_position, ul.dmrs_type_a_position)

    @cached_property
    def _all_tone_hz(self) -> np.ndarray:
        r = self.cfg.radio
        return tone_offsets_hz(np.arange(self.numerology.num_subcarriers), r.scs_hz, r.num_prb)

    @cached_property
    def flow_static(self) -> np.ndarray:
        """Static channel of the flow UE (``ues[0]``) on every subcarrier ``[rx, 12 num_prb]``:
        the PUSCH's channel (:mod:`isac_cli.channel.scheduler`)."""
        pc = self.pairs[0]
        paths = self.tracer.static_paths(pc.tx.positions_m, self.rx.positions_m, pc.tx.centre_m, self.rx.centre_m)
        kept, _ = truncate_static(paths, self.cfg.channel.num_static_taps)
        if not kept.num_paths:
            return np.zeros((self.rx.num_elements, len(self._all_tone_hz)), complex)
        return channel_on_tones(kept.delay_s, kept.gain, self.carrier_hz, self._all_tone_hz, pc.ref_delay_s)[:, 0]

    def flow_channel(self, c: int) -> np.ndarray:
        """Channel of the flow UE on every subcarrier at the SRS occasions of CPI ``c``,
        static paths plus echoes ``[rx, occasion, 12 num_prb]`` (single transmit port)."""
        pc = self.pairs[0]
        h = np.broadcast_to(self.flow_static[:, None, :], (self.rx.num_elements, self.n_occ,
                                                           self.flow_static.shape[-1])).copy()
        t = self.occasion_times(c)
        for traj, rcs in zip(self.trajectories, self.rcs_m2):
            pos, _ = traj.state(t)
            e = self.tracer.echo_paths(pc.tx.positions_m[:1], self.rx.positions_m, pc.tx.centre_m,
                                       self.rx.centre_m, pos, rcs)
            h += channel_on_tones(e.delay_s.transpose(1, 2, 0)[None], e.gain.transpose(1, 2, 0)[None],
                                  self.carrier_hz, self._all_tone_hz, pc.ref_delay_s)[:, 0]
        return h

    def link_trace(self, seed: int):
        """The run's uplink slots (:class:`isac_cli.channel.scheduler.LinkTrace`), computed once
        per seed for all CPIs in time order (buffer, outer loop and HARQ state carry over)."""
        cache = self.__dict__.setdefault("_link_traces", {})
        if seed not in cache:
            ul = self.cfg.channel.uplink
            sch = UplinkScheduler(ul, self.uplink_frame, self.cfg.radio.num_prb, self.tone_power_mw, self.noise_sc_mw,
                                  self.numerology.fft_size)
            cache[seed] = sch.run(self.flow_static, self.num_cpi, self.n_occ, seed)
        return cache[seed]

    def _exact_window_peaks(self, c: int, seed: int) -> np.ndarray:
        """Exact peaks of the PUSCH and idle uplink symbols of each occasion window of CPI ``c``:
        QAM payload from the seeded ``payload`` stream on the grant's REs (:func:`pusch_grid`),
        through the channel, OFDM (N_FFT samples, orthonormal), thermal noise. ``[occ, G, rx]``
        with the groups of :meth:`LinkTrace.window_groups` (slow: validation use)."""
        tr = self.link_trace(seed)
        fr = self.uplink_frame
        num = self.numerology
        n_prb = self.cfg.radio.num_prb
        h = self.flow_static  # [rx, sc]: the PUSCH's channel (module docstring of .scheduler)
        rng = rng_for(seed, "channel", "payload", c)
        rows = tr.rows(c)
        n_w = len(tr.window)
        n_rx = h.shape[0]
        out = np.zeros((self.n_occ, 2 * n_w + 1, n_rx))
        sc = np.sqrt(self.noise_sc_mw / 2)
        for l in range(self.n_occ):
            idle = 0
            for j, off in enumerate(tr.window):
                r = rows[l * n_w + j]
                n_sym = int(tr.slots["n_symbols"][r])
                if tr.slots["kind"][r] == 0:
                    idle += 14 - (off == 0)
                    continue
                idle += 14 - n_sym - (off == 0)
                g = fr.resource_grid(int(off), n_prb, (0, int(tr.slots["n_prb"][r])), self.pairs[0].subcarriers)
                x = pusch_grid(rng, g, int(tr.slots["qm"][r]), self.tone_power_mw)[:n_sym]  # [sym, sc]
                f = h[:, None, :] * x[None]  # [rx, sym, sc]
                nb = (np.arange(f.shape[-1]) - f.shape[-1] // 2) % num.fft_size
                grid = np.zeros((n_rx, n_sym, num.fft_size), complex)
                grid[..., nb] = f
                y = np.fft.ifft(grid, axis=-1, norm="ortho")
                y += sc * (rng.standard_normal(y.shape) + 1j * rng.standard_normal(y.shape))
                pk = np.maximum(np.abs(y.real), np.abs(y.imag)).max(axis=-1)  # [rx, sym]
                dm = np.zeros(n_sym, bool)
                dm[list(fr.dmrs_symbols(n_sym))] = True
                out[l, 2 * j] = pk[:, ~dm].max(axis=1)
                out[l, 2 * j + 1] = pk[:, dm].max(axis=1)
            if idle:
                w = sc * (rng.standard_normal((n_rx, idle * num.fft_size)) + 1j * rng.standard_normal((n_rx, idle * num.fft_size)))
                out[l, -1] = np.maximum(np.abs(w.real), np.abs(w.imag)).max(axis=1)
        return out

    @cached_property
    def pair_diagnostics(self) -> list[dict]:
        """Per pair: static-path tone SNR [dB] and the static-tap audit (CPI-independent)."""
        out = []
        for pc in self.pairs:
            with np.errstate(divide="ignore"):  # no static path at all (-inf dB) is a valid answer
                d = {"static_tone_snr_db": float(10 * np.log10(np.mean(np.abs(pc.h_static) ** 2, dtype=np.float64)
                                                                 / self.tone_noise_var(pc.tx.num_elements)))}
            d.update({k: v for k, v in pc.audit.items() if k != "static_taps_kept"})
            out.append(d)
        return out

    # -- truth ------------------------------------------------------------------------------
    def echo_rcs_dbsm(self, target: int, pair: int, times_s: np.ndarray) -> np.ndarray:
        """Bistatic RCS [dBsm] the rendered echo taps carry, per (time, rx element, tx element),
        NaN where the echo is not visible: the tracer's tap gains ``g`` (those
        :meth:`true_channel` adds) give the echo power ``P_t |g|^2``, inverted through the
        bistatic radar equation (:func:`~isac_cli.channel.link_budget.rcs_for_echo_power_dbsm`)
        with each element pair's own leg lengths (App. Detector characterization).

        Returns float array [time, rx, tx].
        """
        pc = self.pairs[pair]
        pos, _ = self.trajectories[target].state(np.asarray(times_s, float))
        e = self.tracer.echo_paths(pc.tx.positions_m, self.rx.positions_m, pc.tx.centre_m, self.rx.centre_m, pos,
                                   self.rcs_m2[target])
        r_rx = np.linalg.norm(pos[:, None, :] - self.rx.positions_m[None], axis=-1)[:, :, None]  # [T, rx, 1]
        r_tx = np.linalg.norm(pos[:, None, :] - pc.tx.positions_m[None], axis=-1)[:, None, :]  # [T, 1, tx]
        v = np.asarray(e.visible, bool)
        vis = np.broadcast_to(v.reshape(v.shape + (1,) * (e.gain.ndim - v.ndim)), e.gain.shape)
        out = np.full(e.gain.shape, np.nan)
        if vis.any():
            p_tx_dbm = self.cfg.radio.ue_tx_power_dbm
            p_echo_dbm = p_tx_dbm + 10 * np.log10(np.abs(e.gain[vis]) ** 2)
            r_t, r_r = np.broadcast_to(r_tx, e.gain.shape)[vis], np.broadcast_to(r_rx, e.gain.shape)[vis]
            out[vis] = rcs_for_echo_power_dbsm(p_echo_dbm, p_tx_dbm, r_t, r_r, self.carrier_hz)
        return out

    def rendered_rcs_per_cpi(self, target: int, pair: int) -> tuple[np.ndarray, np.ndarray]:
        """Per CPI: the linear mean bistatic RCS [dBsm] of the echo over the CPI's visible samples
        (occasion x element pair; NaN if none) and their number: the truth stage's
        ``rendered_rcs_dbsm`` and ``rendered_rcs_samples``. Arrays [cpi]."""
        t = np.stack([self.occasion_times(c) for c in range(self.num_cpi)])  # [cpi, occ]
        rcs = self.echo_rcs_dbsm(target, pair, t.ravel()).reshape(self.num_cpi, -1)  # [cpi, occ * rx * tx]
        lin = 10 ** (rcs / 10)
        n = np.sum(np.isfinite(lin), axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_db = 10 * np.log10(np.nansum(lin, axis=1) / n)
        return np.where(n > 0, mean_db, np.nan), n

    def truth(self):
        """Truth table rows (list of dicts): one per CPI x target x pair at the CPI centre."""
        import pandas as pd

        cpis = np.arange(self.num_cpi)
        tc = self.cpi_centre(cpis)
        frames = []
        for i, (tcfg, traj, rcs) in enumerate(zip(self.cfg.targets, self.trajectories, self.rcs_m2)):
            pos, vel = traj.state(tc)
            for k, pc in enumerate(self.pairs):
                rendered = self.rendered_rcs_per_cpi(i, k)
                obs = pc.pair.observables(pos, vel)
                e = self.tracer.echo_paths(pc.tx.centre_m[None], self.rx.centre_m[None], pc.tx.centre_m,
                                           self.rx.centre_m, pos, rcs)
                beta_deg = np.degrees(obs["bistatic_angle_rad"])
                frames.append(pd.DataFrame({
                    "cpi": cpis, "t_s": tc, "target": tcfg.name, "pair": k,
                    "x_m": pos[:, 0], "y_m": pos[:, 1], "z_m": pos[:, 2],
                    "vx_mps": vel[:, 0], "vy_mps": vel[:, 1], "vz_mps": vel[:, 2],
                    "excess_range_m": obs["excess_range_m"], "range_rate_mps": obs["range_rate_mps"],
                    "azimuth_deg": np.degrees(obs["azimuth_rad"]), "elevation_deg": np.degrees(obs["elevation_rad"]),
                    "bistatic_angle_deg": beta_deg, "visible": e.visible,
                    "blind_zone": beta_deg >= self.cfg.blind_zone_bistatic_angle_deg,
                    "observable": e.visible & (beta_deg < self.cfg.blind_zone_bistatic_angle_deg),
                    "rcs_dbsm": 10 * np.log10(rcs),
                    "rendered_rcs_dbsm": rendered[0], "rendered_rcs_samples": rendered[1],
                }))
        if not frames:
            return pd.DataFrame(columns=["cpi", "t_s", "target", "pair", "x_m", "y_m", "z_m", "vx_mps", "vy_mps",
                                         "vz_mps", "excess_range_m", "range_rate_mps", "azimuth_deg",
                                         "elevation_deg", "bistatic_angle_deg", "visible", "blind_zone", "observable",
                                         "rcs_dbsm", "rendered_rcs_dbsm", "rendered_rcs_samples"])
        return pd.concat(frames, ignore_index=True).sort_values(["cpi", "target", "pair"], kind="stable").reset_index(drop=True)
