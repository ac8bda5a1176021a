"""The dashboard: JSON state endpoint, and the page in Debian's headless Chromium (Playwright).

The browser test runs where /usr/bin/chromium and the playwright package are installed (.ci/run
installs them) and is skipped elsewhere. Its screenshot is a test artifact under the test's tmp dir.
"""

import json
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pandas as pd
import pytest

pytest.importorskip("fastapi", reason="the live extra (fastapi) is not installed")
pytest.importorskip("uvicorn", reason="the live extra (uvicorn) is not installed")

from isac_cli.campaign.executor import execute, plan  # noqa: E402
from isac_cli.campaign.manifest import load_campaign  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A recorded run (batch, 12 CPIs) and a dashboard serving it."""
    d = tmp_path_factory.mktemp("dash")
    m = d / "run12.yaml"
    m.write_text(f"campaign: dash12\nextends: {SMOKE}\nnum_cpi: 12\nconfigurations: {{baseline: {{}}}}\n")
    job = plan(load_campaign(m), d / "out")[0]
    execute(job)
    yield from _serve(job.run_dir)


def _recorded(manifest: Path, text: str):
    """Write ``text`` to ``manifest``, run its one run in batch, serve it: yields (run_dir, url)."""
    manifest.write_text(text)
    job = plan(load_campaign(manifest, allow_outside=True), manifest.parent / "out")[0]
    assert execute(job) == "done"
    yield from _serve(job.run_dir)


def _serve(run_dir: Path):
    """A dashboard serving the recorded run at ``run_dir``: yields (run_dir, url)."""
    p = subprocess.Popen([sys.executable, "-m", "isac_cli.cli", "dashboard", "--run", str(run_dir), "--listen",
                          "127.0.0.1:0"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    url = None
    deadline = time.monotonic() + 60
    for line in p.stderr:
        if " at http://" in line:
            url = line.split(" at ", 1)[1].split()[0]
            break
        assert time.monotonic() < deadline
    assert url, "the dashboard did not start"
    threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()
    yield run_dir, url
    p.terminate()
    p.wait(10)


def _get(url: str):
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.loads(r.read())


def test_state_endpoint_is_a_function_of_the_store(recorded):
    d, url = recorded
    a, b = _get(url + "api/state?cpi=5"), _get(url + "api/state?cpi=5")
    assert a == b and a["cpi"] == 5 and a["last_cpi"] == 11
    tracks = pd.read_parquet(d / "tracks.parquet")
    assert len(a["tracks"]) == (tracks.cpi == 5).sum()
    assert [t["cpi"] for t in a["truth"]] == list(range(6))  # the truth path up to the CPI
    assert _get(url + "api/state")["cpi"] == 11  # no cpi: the newest
    for bad in ("five", "%C2%B2", "--5", "1" * 5000, "1.5"):  # '²' passes str.isdigit; 5000 digits int()
        with pytest.raises(urllib.error.HTTPError) as ei:
            _get(url + f"api/state?cpi={bad}")
        assert ei.value.code == 400, bad
    assert _get(url + "api/state?cpi=-3")["cpi"] == 0  # before the first CPI: clamped
    meta = _get(url + "api/meta")
    assert meta["run_id"] == "dash12/baseline/seed-7" and ["UE", "ue1", "(55, 0, 1.5)"] in meta["params"]


def _expected_error_points(d: Path) -> int:
    """CPIs with a confirmed or coasted track (one target): computed here from the Parquet tables."""
    t = pd.read_parquet(d / "tracks.parquet")
    return int(t[t.status.isin(["confirmed", "coasted"])].cpi.nunique())


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)")
def test_dashboard_in_headless_chromium(recorded, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
    d, url = recorded
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        page.goto(url + "?play=1&interval=250")
        page.wait_for_function("window.__isac.polls >= 1 && window.__isac.markers.length > 0", timeout=30000)
        first = page.evaluate("({cpi: window.__isac.cpi, polls: window.__isac.polls, m: window.__isac.markers[0]})")
        page.wait_for_function(f"window.__isac.polls > {first['polls']} && window.__isac.cpi !== {first['cpi']} "
                               "&& window.__isac.markers.length > 0", timeout=30000)
        second = page.evaluate("({cpi: window.__isac.cpi, m: window.__isac.markers[0]})")
        # the track marker moved on the canvas between the two polls ...
        moved = ((second["m"]["x_px"] - first["m"]["x_px"]) ** 2 + (second["m"]["y_px"] - first["m"]["y_px"]) ** 2) ** 0.5
        assert moved > 0.5, (first, second)
        # ... and is drawn there, in its track's colour
        rgb = page.evaluate(f"Array.from(document.getElementById('map').getContext('2d')"
                            f".getImageData({int(second['m']['x_px'])}, {int(second['m']['y_px'])}, 1, 1).data)")
        want = second["m"]["color"].lstrip("#")
        assert rgb[:3] == [int(want[i:i + 2], 16) for i in (0, 2, 4)]
        # seek to the last CPI: the error series holds one point per CPI with a track
        page.click("#play")  # pause
        page.eval_on_selector("#seek", "el => { el.value = el.max; el.dispatchEvent(new Event('input')); }")
        page.wait_for_function("window.__isac.cpi === 11", timeout=30000)
        n_dx = page.locator("#errors circle.pt-dx").count()
        n_dy = page.locator("#errors circle.pt-dy").count()
        expected = _expected_error_points(d)
        assert n_dx == n_dy == expected == page.evaluate("window.__isac.errorPoints") and expected > 5
        assert page.locator("#params tr").count() > 10
        shot = tmp_path / "dashboard.png"
        page.screenshot(path=str(shot))
        browser.close()
    assert shot.stat().st_size > 10_000
    print(f"screenshot: {shot}")


def test_dashboard_of_a_missing_run_is_one_line_and_creates_nothing(tmp_path):
    from typer.testing import CliRunner

    from isac_cli.cli import app

    typo = tmp_path / "runs" / "flat_los" / "baselin" / "seed-1001"
    res = CliRunner().invoke(app, ["dashboard", "--run", str(typo), "--follow"])
    assert res.exit_code == 2 and res.output.strip() == f"error: --run {typo}: no such run directory"
    assert not (tmp_path / "runs").exists()


@pytest.fixture(scope="module")
def recorded_two(tmp_path_factory):
    """A recorded two-UAV run (8 CPIs: the smoke transit and a second one 40 m west of it)."""
    d = tmp_path_factory.mktemp("dash2")
    m = d / "two.yaml"
    yield from _recorded(m, f"campaign: dash2\nextends: {SMOKE}\nnum_cpi: 8\nsensing: {{nms_doppler_radius_bins: 4}}\n"
                 "tracker: {id_policy: unique}\ntargets:\n"
                 "  - {name: north, trajectory: {kind: transit, start_m: [27, -40, 55], end_m: [27, 42, 55], "
                 "speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}\n"
                 "  - {name: <b>west</b>, trajectory: {kind: transit, start_m: [-13, 30, 55], end_m: [-13, -40, 55], "
                 "speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}\n"
                 "configurations: {baseline: {}}\n")


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)")
def test_dashboard_draws_each_target_apart(recorded_two):
    """Two targets: one error line per target and component, named (escaped) in a legend, the
    truth paths in distinct tones."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
    d, url = recorded_two
    state = _get(url + "api/state?cpi=latest")
    assert {t["target"] for t in state["truth"]} == {"north", "<b>west</b>"}
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        page.goto(url + "?cpi=7")
        page.wait_for_function("window.__isac.polls >= 1 && window.__isac.cpi === 7", timeout=30000)
        titles = page.eval_on_selector_all("#errors polyline title", "els => els.map(e => e.textContent)")
        assert sorted(titles) == sorted(f"{n} {k}" for n in ("north", "<b>west</b>") for k in ("dx_m", "dy_m"))
        legend = page.eval_on_selector_all("#errors text", "els => els.map(e => e.textContent)")
        assert "north" in legend and "<b>west</b>" in legend  # shown as text, not markup
        assert page.locator("#errors b").count() == 0
        strokes = page.eval_on_selector_all("#errors polyline", "els => els.map(e => e.getAttribute('stroke'))")
        assert len(set(strokes)) == 2  # one tone per target
        browser.close()


def test_error_series_pairs_targets_and_tracks_one_to_one():
    """Two targets, one track near both and one farther: nearest-per-target would give both the
    same track; the series pairs them one to one (minimum total distance). One target: nearest."""
    from isac_cli.live.dashboard import error_series

    truth = [{"cpi": 0, "target": "a", "x_m": 0.0, "y_m": 0.0}, {"cpi": 0, "target": "b", "x_m": 4.0, "y_m": 0.0}]
    tracks = [{"cpi": 0, "track": 1, "status": "confirmed", "x_m": 1.0, "y_m": 0.0},
              {"cpi": 0, "track": 2, "status": "coasted", "x_m": 9.0, "y_m": 0.0},
              {"cpi": 0, "track": 3, "status": "tentative", "x_m": 4.0, "y_m": 0.0}]  # not a hypothesis
    s = error_series(truth, tracks)
    assert [p["track"] for p in s["a"]] == [1] and [p["track"] for p in s["b"]] == [2]
    assert s["b"][0]["dx_m"] == 5.0
    one = error_series(truth[1:], tracks)
    assert [p["track"] for p in one["b"]] == [1]


def test_iso_range_curve_lies_on_the_spheroid_and_the_ray_on_the_bearing():
    """Every drawn point satisfies |p - gNB| + |p - UE| = dR + L at the height prior (1e-6 m);
    the ray ends on the curve within half a sample step of the measured bearing; arc points lie
    within two azimuth sigmas of it; a height the spheroid does not reach draws nothing."""
    import math

    import numpy as np

    from isac_cli.live.dashboard import detection_geometry

    pair = {"gnb_m": [24.0, 45.0, 10.0], "ue_m": [24.0, -45.0, 1.5], "yaw_deg": -86.2}
    g, u = np.array(pair["gnb_m"]), np.array(pair["ue_m"])
    det = {"excess_range_m": 50.0, "azimuth_deg": -3.0}
    geo = detection_geometry(det, pair, 55.0, 9.0)
    total = 50.0 + np.linalg.norm(g - u)
    pts = np.array([p for p in geo["curve"] if p is not None])
    assert len(pts) == 180
    p3 = np.c_[pts, np.full(len(pts), 55.0)]
    assert np.abs(np.linalg.norm(p3 - g, axis=1) + np.linalg.norm(p3 - u, axis=1) - total).max() < 1e-6
    bearing = math.radians(-86.2 - 3.0)
    end = np.array(geo["ray"][1])
    assert abs(math.remainder(math.atan2(end[1] - g[1], end[0] - g[0]) - bearing, 2 * math.pi)) < math.radians(4.0)
    arc = np.array([p for p in geo["arc"] if p is not None])
    off = np.abs(np.remainder(np.arctan2(arc[:, 1] - g[1], arc[:, 0] - g[0]) - bearing + math.pi, 2 * math.pi) - math.pi)
    assert len(arc) >= 2 and off.max() <= math.radians(18.0)
    none = detection_geometry({"excess_range_m": 1.0, "azimuth_deg": 0.0}, pair, 55.0, 9.0)
    assert all(p is None for p in none["curve"]) and none["ray"][1] is None


def test_rd_record_quantises_the_map_in_db_above_its_median():
    import base64

    import numpy as np

    from isac_cli.live.dashboard import rd_record

    rng = np.random.default_rng(1)
    p = rng.exponential(size=(5, 4))
    p[2, 1] = 1e4  # 40 dB
    range_m, rate = np.array([3.0, 1.0, 2.0, 0.0, 4.0]), np.array([0.5, -0.5, 1.5, -1.5])
    r = rd_record(7, range_m, rate, p)
    q = np.frombuffer(base64.b64decode(r["data"]), np.uint8).reshape(r["num_range"], r["num_rate"])
    ri, di = np.argsort(range_m), np.argsort(rate)
    db = 10 * np.log10(p[np.ix_(ri, di)])
    want = np.clip(np.round((db - np.median(db)) / 0.25), 0, 255)
    assert (q == want).all() and r["range_m"] == [0.0, 4.0] and r["rate_mps"] == [-1.5, 1.5] and r["pair"] == 7


@pytest.fixture(scope="module")
def recorded_cells(tmp_path_factory):
    """A recorded two-cell run (the street canyon's cells 1 and 2, 8 CPIs, maps kept at CPI 5)."""
    d = tmp_path_factory.mktemp("dashcells")
    m = d / "cells.yaml"
    yield from _recorded(m, f"campaign: dashcells\nextends: {ROOT / 'campaigns' / 'multicell.yaml'}\nnum_cpi: 8\n"
                 "seeds: [1001]\nsensing: {range_window: hann, nms_range_radius_bins: 13, nms_doppler_radius_bins: 4,"
                 " rd_snapshot_cpis: [5], cfar: {threshold_mode: closed_form}}\n"
                 "targets:\n  - {name: uav1, rcs: {kind: explicit, rcs_dbsm: 13.9}, trajectory: {kind: transit, "
                 "start_m: [27.0, -30.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}}\n"
                 "configurations:\n  two:\n    cells:\n      - gnb: {name: gnb2, position_m: [24.0, 45.0, 10.0], "
                 "yaw_deg: -86.2, array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}\n"
                 "        ues: [{name: ue2, position_m: [24.0, -45.0, 1.5]}]\n")


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)")
def test_operator_display_draws_every_element(recorded_cells, tmp_path):
    """The display's drawn elements, read from the page's state (not pixels), against the run:
    both cells' gNBs and UEs, the scene's buildings, one iso-range curve, arc and ray per
    detection of the CPI, a trail and a 2-sigma ellipse per track, one heat-map per pair where
    the run kept maps (CPI 5) and none elsewhere, metric ticks over the scene and a scale bar
    of the map's own scale."""
    import yaml

    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
    d, url = recorded_cells
    scene = yaml.safe_load((d / "run.yaml").read_text())["scene"]
    det = pd.read_parquet(d / "detections.parquet")
    state = _get(url + "api/state?cpi=5")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1340, "height": 1000})
        page.goto(url + "?cpi=5")
        page.wait_for_function("window.__isac.polls >= 1 && window.__isac.cpi === 5", timeout=30000)
        drawn = page.evaluate("window.__isac.drawn")
        assert drawn["gnbs"] == 2 and drawn["ues"] == 2 and drawn["buildings"] == len(scene["buildings"]) > 0
        n5 = int((det.cpi == 5).sum())
        with_curve = sum(any(p is not None for p in x["curve"]) for x in state["detections"])
        assert len(state["detections"]) == n5 > 0 and drawn["curves"] == with_curve
        assert drawn["arcs"] == sum(sum(p is not None for p in x["arc"]) > 1 for x in state["detections"])
        assert drawn["rays"] == sum(x["ray"][1] is not None for x in state["detections"]) > 0
        assert drawn["tracks"] == len(state["tracks"]) > 0
        assert drawn["ellipses"] == sum(t["ellipse"] is not None for t in state["tracks"])
        assert drawn["trails"] == sum(len(v) > 1 for v in state["trails"].values()) > 0
        assert drawn["rdmaps"] == 2 == page.locator("#rd canvas.rdmap").count()
        x0, x1 = scene["boundary_x_m"]
        y0, y1 = scene["boundary_y_m"]
        s = min((740 - 72) / (x1 - x0), (480 - 72) / (y1 - y0))  # the map's px per m (36 px margins)
        assert drawn["scale"]["px"] == pytest.approx(drawn["scale"]["m"] * s)
        assert min(drawn["ticks"]["x"]) - x0 < drawn["scale"]["m"] and x1 - max(drawn["ticks"]["x"]) < drawn["scale"]["m"]
        shot = tmp_path / "operator_display.png"
        page.screenshot(path=str(shot), full_page=True)
        page.eval_on_selector("#seek", "el => { el.value = 2; el.dispatchEvent(new Event('input')); }")
        page.wait_for_function("window.__isac.cpi === 2", timeout=30000)
        assert page.evaluate("window.__isac.drawn.rdmaps") == 0 and page.locator("#rd .none").count() == 2
        browser.close()
    assert shot.stat().st_size > 10_000
