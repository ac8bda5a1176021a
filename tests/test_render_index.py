"""The render context's (campaign, metric, pair, target) index selects exactly the rows the four
equality masks over the tidy table select, in table order."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from isac_cli.report.render import Context


def test_index_selects_the_masked_rows_in_order():
    rng = np.random.default_rng(3)
    n = 600
    tidy = pd.DataFrame({"campaign": rng.choice(["flat_los", "nlos", "upa"], n),
                         "configuration": rng.choice(["baseline", "testbed"], n),
                         "family": rng.choice(["tracking", "measurement"], n),
                         "metric": rng.choice(["dx_rmse_m", "nis", "coverage_pct"], n),
                         "pair": rng.choice([-1, 0, 1], n), "target": rng.choice(["*", "uav1", "uav2"], n),
                         "seed": rng.integers(1001, 1006, n), "value": rng.normal(size=n)})
    tidy = tidy.iloc[rng.permutation(n)]  # an index that is not a range
    ctx = Context(tidy)
    for c, m, p, t in itertools.product(["flat_los", "nlos", "upa", "absent"], ["dx_rmse_m", "nis", "none"],
                                        [-1, 0, 1, 0.0, np.int64(1)], ["*", "uav1", "uav2"]):
        want = tidy[(tidy.campaign == c) & (tidy.metric == m) & (tidy.pair == p) & (tidy.target == t)]
        pd.testing.assert_frame_equal(ctx.rows_of(c, m, p, t), want)
