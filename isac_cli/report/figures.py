"""``isac figures``: every family's figures from the runs (PDF and PNG, column width).

A figure is registered by its family (:func:`isac_cli.plugins.figure`) with the campaign and
configuration it draws; it reads only stored tables (:mod:`.reading`: never a node's
computation) and takes its limits from the data. A figure whose campaign has no runs is
skipped with a note, so a partial ``outputs/`` still draws the rest.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..campaign.store import _atomic, seed_dirs
from ..plugins import FIGURES, load_families


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 8, "axes.labelsize": 8, "legend.fontsize": 7, "figure.dpi": 150,
                         "savefig.bbox": "tight"})
    return plt


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    files = []
    for ext in ("pdf", "png"):
        p = out_dir / f"{name}.{ext}"
        _atomic(p, lambda tmp, e=ext: fig.savefig(tmp, format=e))
        files.append(p)
    return files


def make_figures(out: Path, names: list[str] | None = None, log=None) -> list[Path]:
    """Draw every registered figure (or ``names``) whose campaigns have runs.

    All or nothing: every figure is drawn into a staging folder first and moved into
    ``<out>/figures/`` only once all of them are drawn, so a figure that fails (a damaged run)
    leaves the folder as it was, not half old and half new."""
    load_families()
    plt = _plt()
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    staging = fig_dir / f".staging-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        staged = []
        for name in names or FIGURES.names():
            f = FIGURES.get(name)
            need = [(f.campaign, f.configuration), *f.extra]
            lacking = [f"{c}/{k}" for c, k in need if not seed_dirs(out, c, k)]
            if lacking:
                if log:
                    log(f"skipped {name}: no runs of {', '.join(lacking)}")
                continue
            fig = f.draw(out, plt)
            staged.extend(_save(fig, staging, name))
            plt.close("all")
        files = []
        for p in staged:
            os.replace(p, fig_dir / p.name)
            files.append(fig_dir / p.name)
        return files
    finally:
        plt.close("all")
        shutil.rmtree(staging, ignore_errors=True)
