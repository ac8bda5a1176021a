"""Channel-stage time for one flat-LOS transit (64 CPIs) at each fidelity level."""

import sys
import time
from pathlib import Path

from isac_cli.campaign.manifest import deep_merge, load_campaign, RunConfig
from isac_cli.channel.emulator import ChannelEmulator

ROOT = Path(__file__).resolve().parents[1]
camp = load_campaign(ROOT / "campaigns" / "flat_los.yaml")
base = camp.configs["baseline"].model_dump(mode="json")
for fid in ("estimate", "waveform"):
    cfg = RunConfig.model_validate(deep_merge(base, {"channel": {"fidelity": fid}}))
    em = ChannelEmulator(cfg, camp.scene)
    t0 = time.perf_counter()
    for c in range(em.num_cpi):
        em.cpi(c, 1001)
    dt = time.perf_counter() - t0
    print(f"channel stage, {fid:8s}: {dt:.2f} s for {em.num_cpi} CPIs ({dt / em.num_cpi * 1e3:.1f} ms per CPI)")
    sys.stdout.flush()
