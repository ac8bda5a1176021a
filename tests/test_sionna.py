"""Cross-validation of the analytic tracer against Sionna RT (skipped without the extra)."""

import numpy as np
import pytest

from isac_cli.channel.emulator import ChannelEmulator
from conftest import run_config

sb = pytest.importorskip("isac_cli.channel.sionna_backend")
ok, why = sb.available()
pytestmark = pytest.mark.skipif(not ok, reason=f"Sionna RT backend unavailable: {why}")


@pytest.mark.parametrize("scene_fixture, rows", [("flat_scene", 1), ("canyon_scene", 1), ("flat_scene", 2)])
def test_static_paths_agree_with_sionna(request, scene_fixture, rows):
    scene = request.getfixturevalue(scene_fixture)
    cfg = run_config(gnb={"position_m": [-75, 0, 10], "array": {"kind": "upa" if rows > 1 else "ula",
                                                                "num_rows": rows, "num_cols": 4}})
    em = ChannelEmulator(cfg, scene)
    pc = em.pairs[0]
    args = (pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m)
    a = em.tracer.static_paths(*args)
    s = sb.SionnaTracer(scene, em.carrier_hz).static_paths(*args)
    assert len(a.kind) == len(s.kind)
    # match paths by delay (kinds are labelled differently by the two backends)
    for i in range(len(a.kind)):
        j = int(np.argmin(np.abs(s.delay_s.mean(axis=(1, 2)) - a.delay_s[i].mean())))
        assert np.allclose(s.delay_s[j], a.delay_s[i], atol=1e-12)  # per element, < 1 ps
        assert 10 * np.log10(s.power()[j] / a.power()[i]) == pytest.approx(0.0, abs=0.01)
        # per-element complex gain (carrier term excluded in both): phases agree
        assert np.allclose(np.angle(s.gain[j] / a.gain[i]), 0.0, atol=2e-3)
