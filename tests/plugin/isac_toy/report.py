"""The toy family's macro family, figure and claim."""

from isac_cli.plugins import claim, figure, macro_family
from isac_cli.report.claims import value
from isac_cli.report.reading import COL_W, family_result, run_dir

macro_family("TOYpeak", "toy", "baseline", doc="the toy campaign's only configuration")


@figure("toy_snr", "toy")
def toy_snr(out, plt):
    t = family_result(run_dir(out, "toy"), "toy_peak").tables["per_cpi"]
    fig, ax = plt.subplots(figsize=(COL_W, 2.0))
    ax.plot(t.cpi, t.snr_db, "o-")
    ax.set_xlabel("CPI")
    ax.set_ylabel("strongest SNR [dB]")
    return fig


@claim("toy_detects", "The toy transit is detected", "strongest SNR above 10 dB", ("TOYpeak",), order=1000)
def toy_detects(F):
    v = value(F.stat("max_snr_db"))
    return v > 10.0, f"strongest SNR {v:.1f} dB"
