"""A range gate per bistatic pair (sensing.pair_range_gates_m, issue 23 part 4): each pair's
detections lie in its own gate, a pair's gate leaves the other pair's report bit for bit as it is
under that gate alone, and the report's fields are sized by the envelope range_gate_m."""

import numpy as np

from conftest import run_config
from isac_cli.campaign.stages import compute_sensing, compute_truth

UES = [dict(name="ue1", position_m=[55.0, 0.0, 1.5], comb_offset=0, cyclic_shift=0),
       dict(name="ue2", position_m=[-50.0, 0.0, 1.5], comb_offset=1, cyclic_shift=4)]


def _sense(flat_scene, **sensing):
    cfg = run_config(num_cpi=3, ues=UES, sensing={"range_gate_m": [0.0, 200.0], "keep_within_db": 40.0, **sensing})
    return cfg, compute_sensing(cfg.scenario(), cfg.sensing, flat_scene, 7, None)["detections"]


def test_each_pair_is_gated_by_its_own_gate(flat_scene):
    cfg, common = _sense(flat_scene)
    _, own = _sense(flat_scene, pair_range_gates_m=[[0.0, 85.0], [0.0, 200.0]])
    truth = compute_truth(cfg.scenario(), flat_scene, 7, None)["truth"]
    far = truth[truth.pair == 1].excess_range_m
    assert far.min() > 170.0  # UE2's echo lies beyond pair 0's gate: the wide gate is for it alone
    assert own[own.pair == 0].excess_range_m.max() <= 85.0
    # pair 1 keeps the 200 m gate: its report is the common-gate run's, bit for bit, echo included
    a, b = (d[d.pair == 1].reset_index(drop=True) for d in (own, common))
    assert a.equals(b)
    top = a[a["rank"] == 0].excess_range_m.to_numpy()
    assert np.all(np.abs(top - far.to_numpy()[: len(top)]) < 10.0)
    # pair 0 under its own gate is the single-gate run of [0, 85] for that pair
    _, narrow = _sense(flat_scene, range_gate_m=[0.0, 85.0])
    c0 = own[own.pair == 0].drop(columns=[]).reset_index(drop=True)
    n0 = narrow[narrow.pair == 0].reset_index(drop=True)
    assert np.array_equal(c0.excess_range_m.to_numpy(), n0.excess_range_m.to_numpy())
    assert np.array_equal(c0.snr_db.to_numpy(), n0.snr_db.to_numpy())
