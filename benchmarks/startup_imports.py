"""Start-up import cost of the ``isac`` command line (``python -X importtime``; never a timed test).

For ``import isac_cli.cli`` (what ``isac --help`` pays), for ``isac validate`` on the flat-LOS
manifest and for a one-seed ``isac run`` of its baseline (into a temporary folder), prints the total import time (sum of the per-module self times) and the heavy
third-party packages pulled in (outermost only), each with the isac_cli module that imported
it, i.e. the module to make lazy. Run from the repository root: python benchmarks/startup_imports.py
"""

import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy.stats", "scipy.optimize", "scipy.integrate", "scipy.signal", "scipy.special", "scipy.fft",
         "scipy.linalg", "scipy.ndimage", "pandas", "pyarrow", "filterpy", "rich", "matplotlib", "sionna")
LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)")


def profile(args: list[str]) -> None:
    err = subprocess.run([sys.executable, "-X", "importtime", *args], cwd=ROOT, capture_output=True,
                         text=True).stderr
    rows = [(int(m[1]), int(m[2]), len(m[3]) // 2, m[4]) for m in map(LINE.match, err.splitlines()) if m]
    total_ms = sum(r[0] for r in rows) / 1e3
    print(f"{' '.join(args)}: {total_ms:.0f} ms of imports ({len(rows)} modules)")
    # -X importtime prints children before their parent: a module's importer is the next line
    # at a smaller depth
    for i, (_, cum, depth, name) in enumerate(rows):
        if name not in HEAVY:
            continue
        chain, d = [], depth
        for _, _, dj, nj in rows[i + 1:]:
            if dj < d:
                chain.append(nj)
                d = dj
        if any(c in HEAVY for c in chain):
            continue  # counted under the heavy package that pulled it in
        via = next((c for c in chain if c.startswith("isac_cli")), None)
        print(f"  {name:16s} {cum / 1e3:7.1f} ms, first imported "
              + (f"via {via}" if via else "at run time (an import inside a function)"))


if __name__ == "__main__":
    profile(["-c", "import isac_cli.cli"])
    profile(["-m", "isac_cli.cli", "validate", "campaigns/flat_los.yaml"])
    with tempfile.TemporaryDirectory() as out:
        profile(["-m", "isac_cli.cli", "run", "campaigns/flat_los.yaml", "-c", "baseline", "-s", "1001",
                 "--out", out, "--force", "-j", "1"])
