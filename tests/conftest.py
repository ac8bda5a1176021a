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

from isac_cli.campaign.manifest import RunConfig
from isac_cli.channel.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
P_GNB = np.array([-75.0, 0.0, 10.0])
P_UE = np.array([55.0, 0.0, 1.5])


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
