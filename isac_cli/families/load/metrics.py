"""The loaded link (paper Appendix "Sensing on a Loaded Link", Table comms, Fig. comms).

Campaigns ``load`` (configurations ``idle`` and ``load``, output gain pinned to one value) and
``load_agc`` (the same arms behind the running-peak AGC: the trap). Per run the ``link``
family reads the ``ul_*`` and output-stage columns the emulator writes to ``cpi.parquet``
(:meth:`isac_cli.channel.scheduler.LinkTrace.cpi_summary`,
:meth:`isac_cli.channel.emulator.ChannelEmulator._waveform_cpi`); the pooled ``link`` family
pairs every loaded configuration with its idle arm by seed, from the rows the runs' family
nodes stored. Figures: :mod:`.figures`.

Throughput is against **radio time** - bits delivered over the radio seconds the CPIs span
(``ul_radio_s``: one CPI = 64 SRS periods = 0.64 s) - never wall-clock time.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...plugins import FamilyResult, RunData, metric_family, pooled_family

REFERENCE_CONFIGURATION = "idle"
# the sensing metrics of Table comms (measurement family) the paired comparison covers
PAIRED_METRICS = ("range_rmse_m", "range_rate_rmse_mps", "azimuth_rmse_deg", "coverage_pct", "single_det_all_pct")
# the output-stage operating point per arm (link family)
LINK_PAIRED = ("output_gain_db", "quant_noise_rel_db", "srs_snr_eff_db")


def link_per_cpi(cpi: pd.DataFrame) -> pd.DataFrame:
    """One row per CPI (the link is the UE's, not the pair's) with radio time and rates."""
    c = cpi[~cpi.dropped] if "dropped" in cpi else cpi
    c = c.sort_values(["cpi", "pair"]).drop_duplicates("cpi").reset_index(drop=True)
    out = c[["cpi", "t_s"]].copy()
    for k in ("ul_radio_s", "ul_grants", "ul_data_grants", "ul_mcs_mean", "ul_prb_mean", "ul_prb_per_slot",
              "ul_tb_errors", "ul_user_bits", "ul_tb_bits", "ul_sinr_db", "ul_bler_mean", "output_gain_db",
              "clipped_samples", "quant_noise_rel_db", "pusch_peak_over_srs_db"):
        if k in c:
            out[k] = c[k].to_numpy(float)
    radio = out.ul_radio_s.to_numpy()
    out["radio_time_s"] = np.cumsum(radio)
    out["throughput_mbps"] = out.ul_user_bits / radio / 1e6
    out["mac_throughput_mbps"] = out.ul_tb_bits / radio / 1e6
    out["cum_throughput_mbps"] = np.cumsum(out.ul_user_bits) / out.radio_time_s / 1e6
    return out


@metric_family("link", reads=("cpi",))
def link_family(run: RunData) -> FamilyResult:
    """UL throughput against radio time, mean MCS, PRBs, BLER; output-stage gain, clipping,
    quantisation noise and the SRS estimate's effective SNR."""
    res = FamilyResult()
    cpi = run.table("cpi")
    if "ul_radio_s" not in cpi:
        return res
    per = link_per_cpi(cpi)
    radio = float(per.ul_radio_s.sum())
    grants = float(per.ul_grants.sum())
    w = per.ul_grants.to_numpy()
    has = w > 0
    m = {
        "radio_s": radio,
        "grants": grants,
        "throughput_mbps": float(per.ul_user_bits.sum() / radio / 1e6),
        "mac_throughput_mbps": float(per.ul_tb_bits.sum() / radio / 1e6),
        "mcs": float(np.average(per.ul_mcs_mean[has], weights=w[has])) if has.any() else float("nan"),
        "prb": float(np.average(per.ul_prb_mean[has], weights=w[has])) if has.any() else float("nan"),
        "prb_per_slot": float(per.ul_prb_per_slot.mean()),
        "bler_pct": 100.0 * float(per.ul_tb_errors.sum() / grants) if grants else float("nan"),
        "sinr_db": float(np.average(per.ul_sinr_db[has], weights=w[has])) if has.any() else float("nan"),
        "offered_mbps": float(run.config.channel.uplink.offered_rate_mbps) if run.config.channel.uplink else 0.0,
    }
    if "output_gain_db" in per:
        m.update({"output_gain_db": float(per.output_gain_db.mean()), "output_gain_min_db": float(per.output_gain_db.min()),
                  "output_gain_max_db": float(per.output_gain_db.max()),
                  "clipped_samples": float(per.clipped_samples.sum()),
                  "clipped_cpis": float((per.clipped_samples > 0).sum())})
    if "quant_noise_rel_db" in per:
        m["quant_noise_rel_db"] = float(10 * np.log10(np.mean(10 ** (per.quant_noise_rel_db / 10))))
        m["pusch_peak_over_srs_db"] = float(per.pusch_peak_over_srs_db.mean())
    c = cpi[~cpi.dropped] if "dropped" in cpi else cpi
    if "srs_snr_eff_db" in c:
        eff = 10 * np.log10(np.mean(10 ** (c.srs_snr_eff_db / 10)))
        th = 10 * np.log10(np.mean(10 ** (c.srs_snr_thermal_db / 10)))
        m.update({"srs_snr_eff_db": float(eff), "srs_snr_thermal_db": float(th), "srs_snr_loss_db": float(th - eff)})
    res.add(m)
    res.tables["per_cpi"] = per
    return res


def reference_of(configuration: str, configurations) -> str | None:
    """The idle arm a configuration is paired with: ``load`` -> ``idle``, ``load_q8`` ->
    ``idle_q8`` (same output stage), else ``idle``; None for an idle arm itself."""
    if configuration.startswith(REFERENCE_CONFIGURATION):
        return None
    twin = configuration.replace("load", REFERENCE_CONFIGURATION, 1)
    return twin if twin in configurations else REFERENCE_CONFIGURATION


def paired_differences(runs: list[RunData], metrics: tuple[str, ...] = PAIRED_METRICS + LINK_PAIRED) -> pd.DataFrame:
    """Per seed and loaded configuration: ``value - value(its idle arm)`` (:func:`reference_of`)
    of each metric of the measurement and link families (pooled rows).

    Columns: configuration, reference, seed, metric, value, reference_value, difference. Seeds
    without a reference run are left out (the comparison is paired by construction).
    """
    rows = []
    for r in runs:
        for fam in ("measurement", "link"):
            if fam not in r.config.metrics.families:
                continue
            for row in r.family_result(fam).rows:
                if row["metric"] in metrics and row["pair"] == -1 and row["target"] == "*":
                    rows.append({"configuration": r.record["configuration"], "seed": int(r.record["seed"]),
                                 "metric": row["metric"], "value": float(row["value"])})
    t = pd.DataFrame(rows, columns=["configuration", "seed", "metric", "value"])
    confs = set(t.configuration)
    parts = []
    for conf in sorted(confs):
        ref = reference_of(conf, confs)
        if ref is None or ref not in confs:
            continue
        a = t[t.configuration == conf]
        b = t[t.configuration == ref][["seed", "metric", "value"]].rename(columns={"value": "reference_value"})
        m = a.merge(b, on=["seed", "metric"])
        m.insert(1, "reference", ref)
        parts.append(m)
    cols = ["configuration", "reference", "seed", "metric", "value", "reference_value", "difference"]
    if not parts:
        return pd.DataFrame(columns=cols)
    out = pd.concat(parts, ignore_index=True)
    out["difference"] = out.value - out.reference_value
    return out[cols].sort_values(["configuration", "metric", "seed"]).reset_index(drop=True)


def paired_summary(diffs: pd.DataFrame) -> pd.DataFrame:
    """Per (configuration, metric): mean and sample sd of the paired differences, the
    seed-to-seed spread (sample sd over seeds of each arm, the larger of the two), whether every
    per-seed difference is exactly zero (``identical``), and whether ``|mean difference| <
    seed-to-seed spread`` or identical - the paper's "differences smaller than the seed-to-seed
    spread in every case", as a computed verdict."""
    rows = []
    for (conf, metric), g in diffs.groupby(["configuration", "metric"], sort=True):
        n = len(g)
        sd_arm = max(g.value.std(ddof=1), g.reference_value.std(ddof=1)) if n > 1 else float("nan")
        mean_d = float(g.difference.mean())
        identical = bool((g.difference == 0).all())
        rows.append({"configuration": conf, "metric": metric, "n": n, "diff_mean": mean_d,
                     "diff_sd": float(g.difference.std(ddof=1)) if n > 1 else float("nan"),
                     "seed_sd": float(sd_arm), "identical": identical,
                     "within_spread": identical or bool(np.isfinite(sd_arm) and abs(mean_d) < sd_arm)})
    return pd.DataFrame(rows, columns=["configuration", "metric", "n", "diff_mean", "diff_sd", "seed_sd", "identical",
                                       "within_spread"])


@pooled_family("link")
def link_pooled(runs: list[RunData]) -> FamilyResult:
    """Paired (by seed) differences against each configuration's idle arm (:func:`reference_of`):
    ``<metric>_diff_mean``, ``_diff_sd``, ``_seed_sd``, ``_identical`` and ``_within_spread`` (1 / 0), with the
    configuration as ``target``: the sensing metrics of Table comms and the output-stage operating
    point (gain, quantisation noise, SRS effective SNR)."""
    res = FamilyResult()
    summ = paired_summary(paired_differences(runs))
    for s in summ.itertuples():
        res.add({f"{s.metric}_diff_mean": s.diff_mean, f"{s.metric}_diff_sd": s.diff_sd,
                 f"{s.metric}_seed_sd": s.seed_sd, f"{s.metric}_within_spread": float(s.within_spread),
                 f"{s.metric}_identical": float(s.identical),
                 f"{s.metric}_n": float(s.n)}, target=s.configuration)
    return res
