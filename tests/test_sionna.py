"""Cross-validation of the analytic tracer against Sionna RT (skipped without the extra)."""

import numpy as np
import pytest

from isac_cli.channel.emulator import ChannelEmulator
from conftest import run_config

sb = pytest.importorskip("isac_cli.channel.sionna_backend")
ok, why = sb.available()
pytestmark = pytest.mark.skipif(not ok, reason=f"Sionna RT backend unavailable: {why}")


def _traced(request, scene_fixture, rows=1, ue_m=(55.0, 0.0, 1.5), num_tx_ports=1):
    """Static paths of both tracers for one gNB-UE pair: (analytic, sionna, carrier [Hz])."""
    scene = request.getfixturevalue(scene_fixture)
    cfg = run_config(gnb={"position_m": [-75, 0, 10], "array": {"kind": "upa" if rows > 1 else "ula",
                                                                "num_rows": rows, "num_cols": 4}},
                     ues=[dict(name="ue1", position_m=list(ue_m), num_tx_ports=num_tx_ports)])
    em = ChannelEmulator(cfg, scene)
    pc = em.pairs[0]
    args = (pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m)
    return em.tracer.static_paths(*args), sb.SionnaTracer(scene, em.carrier_hz).static_paths(*args), em.carrier_hz


def _assert_paths_agree(a, s, carrier_hz):
    """Path by path and element pair by element pair: delay < 1 ps, power 0.01 dB, phase 2 mrad."""
    assert a.gain.shape[1:] == s.gain.shape[1:]
    assert len(a.kind) == len(s.kind)
    # match paths by delay (kinds are labelled differently by the two backends)
    s_mean_s = s.delay_s.mean(axis=(1, 2))
    match = [int(np.argmin(np.abs(s_mean_s - a.delay_s[i].mean()))) for i in range(len(a.kind))]
    assert len(set(match)) == len(match)
    for i, j in enumerate(match):
        # rtol=0: a relative tolerance would allow ~4 ps at these ~400 ns delays
        assert np.allclose(s.delay_s[j], a.delay_s[i], rtol=0, atol=1e-12)  # per element, < 1 ps
        assert 10 * np.log10(s.power()[j] / a.power()[i]) == pytest.approx(0.0, abs=0.01)
        # per-element complex gain (carrier term excluded in both): phases agree
        assert np.allclose(np.angle(s.gain[j] / a.gain[i]), 0.0, rtol=0, atol=2e-3)
        # and the phase the emulator applies, gain * exp(-j 2 pi f_c tau): a swapped element
        # shows up here as the carrier phase of its path-length error
        h_s = s.gain[j] * np.exp(-2j * np.pi * carrier_hz * s.delay_s[j])
        h_a = a.gain[i] * np.exp(-2j * np.pi * carrier_hz * a.delay_s[i])
        assert np.allclose(np.angle(h_s / h_a), 0.0, rtol=0, atol=2e-3)


@pytest.mark.parametrize("scene_fixture, rows", [("flat_scene", 1), ("canyon_scene", 1), ("flat_scene", 2)])
def test_static_paths_agree_with_sionna(request, scene_fixture, rows):
    _assert_paths_agree(*_traced(request, scene_fixture, rows))


# Off the gNB's x axis, so neither array is symmetric about the line of sight and a permuted
# element shows up in its delay. (40, 25) is inside building b2 of the canyon: use the street.
@pytest.mark.parametrize("num_tx_ports", [2, 4])
@pytest.mark.parametrize("scene_fixture, ue_m, rows", [("flat_scene", (40.0, 25.0, 1.5), 1),
                                                      ("canyon_scene", (40.0, 5.0, 1.5), 1),
                                                      ("flat_scene", (40.0, 25.0, 1.5), 2)],
                         ids=["flat-ula", "canyon-ula", "flat-upa"])
def test_multiport_ue_agrees_with_sionna(request, scene_fixture, ue_m, rows, num_tx_ports):
    a, s, carrier_hz = _traced(request, scene_fixture, rows, ue_m, num_tx_ports)
    assert a.gain.shape[2] == num_tx_ports
    if scene_fixture == "canyon_scene":
        assert any(k.startswith("wall:") for k in a.kind)  # a wall reflection is compared too
    _assert_paths_agree(a, s, carrier_hz)


def test_rotation_matrix_matches_sionna():
    """The backend's rotation is Sionna's own (TR 38.901 eq. 7.1-4), applied to column vectors."""
    mi, rt = sb._import_sionna()
    from sionna.rt.utils import rotation_matrix

    for ang in [(-np.pi / 2, 0.0, 0.0), (0.3, -0.7, 1.1)]:
        ref = np.array(rotation_matrix(mi.Point3f(*ang)), float).reshape(3, 3)
        assert np.allclose(sb.rotation_matrix(*ang), ref, atol=1e-6)
    # yaw -90 deg takes the array's local +y (Sionna's columns) onto world +x (the UE's ports)
    assert np.allclose(sb.rotation_matrix(-np.pi / 2) @ [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])


def test_wrong_rotation_is_caught(request, monkeypatch):
    """A mirrored UE array still matches as a set; the traced element positions catch it."""
    true_rot = sb.rotation_matrix
    monkeypatch.setattr(sb, "rotation_matrix", lambda *ang: true_rot(*ang).T)
    with pytest.raises(ValueError, match="traced from other element positions"):
        _traced(request, "flat_scene", 1, (40.0, 25.0, 1.5), 2)
