"""Metric family ``toy_peak``: the strongest reported detection's SNR of a run [dB]."""

from isac_cli.plugins import FamilyResult, RunData, metric_family


@metric_family("toy_peak", reads=("detections",))
def toy_peak(run: RunData) -> FamilyResult:
    det = run.table("detections")
    res = FamilyResult()
    res.add({"max_snr_db": float(det.snr_db.max()), "num_detections": float(len(det))})
    res.tables["per_cpi"] = det.groupby("cpi", as_index=False).snr_db.max()
    return res
