import atexit
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import configuration as _hyp_config, settings

# Test state stays out of the tree: no example database, and Hypothesis' other storage (its
# constants cache) in a temporary directory removed at exit. (pytest's cache provider is off:
# ``-p no:cacheprovider`` in pyproject.toml.)
if not os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY"):
    _hyp_home = tempfile.mkdtemp(prefix="isac-hypothesis-")
    atexit.register(shutil.rmtree, _hyp_home, ignore_errors=True)
    _hyp_config.set_hypothesis_home_dir(_hyp_home)
settings.register_profile("isac", database=None)
settings.load_profile("isac")

# The suite starts many Python processes (the CLI, the live plane, pool workers), each importing
# the package anew. Where the environment forbids bytecode (PYTHONDONTWRITEBYTECODE), each would
# compile it from source again; their bytecode goes to a temporary prefix instead (outside the
# tree, removed at exit). Speed only: nothing a test asserts depends on it.
if os.environ.get("PYTHONDONTWRITEBYTECODE") and not os.environ.get("PYTHONPYCACHEPREFIX"):
    _pyc_home = tempfile.mkdtemp(prefix="isac-pycache-")
    atexit.register(shutil.rmtree, _pyc_home, ignore_errors=True)
    os.environ["PYTHONPYCACHEPREFIX"] = _pyc_home
    del os.environ["PYTHONDONTWRITEBYTECODE"]

from isac_cli.campaign.manifest import RunConfig
from isac_cli.channel.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
P_GNB = np.array([-75.0, 0.0, 10.0])
P_UE = np.array([55.0, 0.0, 1.5])


def mot_scenario(rng: np.random.Generator, num_targets: int, frames: int, spacing_m: float, sigma_m: float,
                 new_identity_p: float, clutter_p: float = 0.0):
    """Synthetic MOT frames for cross-checks against motmetrics: ``(objects, hypotheses)`` frames
    with rows (cpi, target, x_m, y_m) and (cpi, identity, x_m, y_m).

    Target k moves along y at x = k spacing_m (observed with p 0.9); its hypotheses (kept with
    p 0.85, Gaussian position noise sigma_m) take a new identity with p new_identity_p per
    frame; ``clutter_p``: per frame, one clutter hypothesis of its own identity anywhere.
    """
    import pandas as pd

    rows_o, rows_h, nxt = [], [], 100
    for k in range(num_targets):
        y0, vy, cur = rng.uniform(-40, 40), rng.uniform(-3, 3), None
        for f in range(frames):
            if rng.random() < 0.9:
                rows_o.append((f, k, spacing_m * k, y0 + vy * f))
            if cur is None or rng.random() < new_identity_p:
                cur, nxt = nxt, nxt + 1
            if rng.random() < 0.85:
                rows_h.append((f, cur, spacing_m * k + rng.normal(0, sigma_m), y0 + vy * f + rng.normal(0, sigma_m)))
    if clutter_p:
        for f in range(frames):
            if rng.random() < clutter_p:
                rows_h.append((f, 900 + f, rng.uniform(-50, 50), rng.uniform(-50, 50)))
    return (pd.DataFrame(rows_o, columns=["cpi", "target", "x_m", "y_m"]),
            pd.DataFrame(rows_h, columns=["cpi", "identity", "x_m", "y_m"]))


def run_config(**over) -> RunConfig:
    base = dict(
        ues=[dict(name="ue1", position_m=[55.0, 0.0, 1.5])],
        targets=[dict(name="uav1", trajectory=dict(kind="transit", start_m=[27, -40, 55], end_m=[27, 42, 55],
                                                    speed_mps=2.0), rcs=dict(kind="explicit", rcs_dbsm=13.9))],
    )
    base.update(over)
    return RunConfig.model_validate(base)


@pytest.fixture(scope="session")
def flat_scene():
    return load_scene(ROOT / "scenes" / "flat_los.yaml")


@pytest.fixture(scope="session")
def canyon_scene():
    return load_scene(ROOT / "scenes" / "street_canyon.yaml")


@pytest.fixture(params=["numpy", "numba"])
def cfar_backend(request):
    """Both OS-CFAR implementations (the compiled one when the ``fast`` extra is installed)."""
    import importlib.util

    if request.param == "numba" and importlib.util.find_spec("numba") is None:
        pytest.skip("numba (the fast extra) is not installed")
    return request.param
