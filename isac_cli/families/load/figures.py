"""Figures of the loaded link (:mod:`.metrics`), from the runs' stored tables.

* ``comm_kpis`` (campaign ``load``): MCS, PRBs and throughput against radio time, idle dashed,
  loaded solid (paper Fig. comms);
* ``agc_trap`` (campaign ``load_agc``): the mechanism per arm - output gain, quantisation
  noise against thermal noise, and the SRS estimate's effective SNR against radio time;
* ``load_paired`` (campaign ``load``): per-seed differences loaded - idle of the sensing RMSEs
  against the seed-to-seed spread.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...campaign.store import configuration_dir
from ...plugins import figure
from ...report.reading import COL_W, family_result, load_run, run_dir, seed_dirs
from .metrics import paired_differences, paired_summary

ARM_STYLE = {"idle": dict(ls="--", color="tab:blue", label="idle"),
             "load": dict(ls="-", color="tab:red", label="loaded (10 Mbit/s)")}


def _style(conf: str) -> dict:
    if conf in ARM_STYLE:
        return ARM_STYLE[conf]
    base = ARM_STYLE["load" if "load" in conf else "idle"]
    return dict(base, label=base["label"] + (", 8-bit wire" if conf.endswith("_q8") else f" ({conf})"), alpha=0.6, lw=0.8)


def _arms(out: Path, campaign: str) -> list[str]:
    base = configuration_dir(out, campaign, "_").parent
    confs = sorted(p.name for p in base.iterdir() if p.is_dir() and not p.name.startswith("_"))
    return sorted(confs, key=lambda c: (c not in ARM_STYLE, c))


def _per_cpi(out: Path, campaign: str, conf: str) -> pd.DataFrame:
    return family_result(run_dir(out, campaign, conf), "link").tables["per_cpi"]


@figure("comm_kpis", "load", "load", extra=(("load", "idle"),))
def fig_comm_kpis(out: Path, plt):
    """Communication-link KPIs against radio time (first seed; the flow is constant-bit-rate)."""
    fig, axes = plt.subplots(3, 1, figsize=(COL_W, 4.2), sharex=True)
    for conf in ("idle", "load"):
        p = _per_cpi(out, "load", conf)
        st = ARM_STYLE[conf]
        axes[0].plot(p.radio_time_s, p.ul_mcs_mean, **st)
        axes[1].plot(p.radio_time_s, p.ul_prb_mean, **st)
        axes[2].semilogy(p.radio_time_s, np.maximum(p.mac_throughput_mbps, 1e-4), **st)
        if conf == "load":
            axes[2].semilogy(p.radio_time_s, p.cum_throughput_mbps, ":", color=st["color"], label="user data (cumulative)")
    axes[0].set_ylabel("mean MCS")
    axes[1].set_ylabel("PRBs per grant")
    axes[2].set_ylabel("UL throughput [Mbit/s]")
    axes[2].set_xlabel("radio time [s]")
    axes[0].legend(loc="center right")
    axes[2].legend(loc="center right")
    return fig


@figure("agc_trap", "load_agc", "load", extra=(("load_agc", "idle"),))
def fig_agc_trap(out: Path, plt):
    """The output-stage trap: the running-peak AGC gives the weak idle waveform a larger gain than
    the loaded one; quantisation noise and the SRS estimate's effective SNR per arm."""
    fig, axes = plt.subplots(3, 1, figsize=(COL_W, 4.6), sharex=True)
    for conf in _arms(out, "load_agc"):
        d = run_dir(out, "load_agc", conf)
        run = load_run(d)
        p = family_result(d, "link").tables["per_cpi"]
        st = _style(conf)
        c = run.table("cpi")
        c = c[(c.pair == 0) & ~c.dropped].sort_values("cpi")
        axes[0].plot(p.radio_time_s, p.output_gain_db, **st)
        axes[1].plot(p.radio_time_s, p.quant_noise_rel_db, **st)
        axes[2].plot(p.radio_time_s, c.srs_snr_eff_db.to_numpy() - c.srs_snr_thermal_db.to_numpy(), **st)
    axes[0].set_ylabel("output gain [dB]")
    axes[1].set_ylabel("quant. noise\nre thermal [dB]")
    axes[2].set_ylabel("SRS SNR: effective\n- thermal [dB]")
    axes[2].set_xlabel("radio time [s]")
    axes[0].legend(loc="best")
    return fig


@figure("load_paired", "load", "load", extra=(("load", "idle"),))
def fig_load_paired(out: Path, plt):
    """Per-seed loaded - idle differences of the sensing RMSEs, with +-1 seed-to-seed sd."""
    runs = [load_run(d) for conf in ("idle", "load") for d in seed_dirs(out, "load", conf)]
    metrics = ("range_rmse_m", "range_rate_rmse_mps", "azimuth_rmse_deg")
    diffs = paired_differences(runs, metrics=metrics)
    summ = paired_summary(diffs)
    labels = {"range_rmse_m": "range RMSE [m]", "range_rate_rmse_mps": "range-rate RMSE [m/s]",
              "azimuth_rmse_deg": "azimuth RMSE [deg]"}
    fig, axes = plt.subplots(1, 3, figsize=(2 * COL_W, 2.0))
    for ax, m in zip(axes, metrics):
        g = diffs[(diffs.metric == m) & (diffs.configuration == "load")]
        s = summ[(summ.metric == m) & (summ.configuration == "load")].iloc[0]
        ax.axhspan(-s.seed_sd, s.seed_sd, color="0.88", label="seed-to-seed sd")
        ax.axhline(0, color="0.5", lw=0.6)
        ax.plot(np.arange(len(g)), g.difference, "o", color="tab:red", ms=4, label="loaded - idle, per seed")
        ax.axhline(s.diff_mean, color="tab:red", lw=1, label="mean difference")
        ax.set_xticks(np.arange(len(g)), [str(x) for x in g.seed], rotation=45, fontsize=6)
        ax.set_title(labels[m], fontsize=8)
    axes[0].legend(loc="lower left", fontsize=6)
    fig.subplots_adjust(wspace=0.45)
    return fig
