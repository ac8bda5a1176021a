"""Campaign-level nodes: a pooled metric family over every run of a campaign that lists it.

Some results are not a function of one run: a threshold learned on the pooled target-absent
histogram of several seeds and applied to others, a ROC whose false-alarm axis comes from
target-absent runs and whose detection axis from target-present ones (paper App. Detector
characterization, CFAR comparison), paired idle / load differences, latency over every CPI of
every live run. A :class:`PooledJob` computes one such family once the campaign's runs are
complete, from their verified artifacts, and stores it in
``runs/<campaign>/_pooled/<family>/`` (``rows.parquet``, its tables, ``node.yaml``). Its key
hashes the family, its version and the record digest of every run it read, so it is recomputed
exactly when one of them changes. ``isac aggregate`` gathers its rows under configuration
``_pooled`` and seed ``-1``.
"""

from __future__ import annotations

import contextlib
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from ..determinism import one_thread
from ..plugins import POOLED_FAMILIES, families, main_profile, pooled_node_name
from .store import (NODE_RECORD, RECORD_HASH, IntegrityError, bytes_hash, canonical_hash, file_lock,
                    load_verified_run, parquet_bytes, pooled_dir, read_node_artifact, read_node_record,
                    record_digest, rows_frame, warn, write_bytes, write_yaml)


@dataclass(frozen=True)
class PooledJob:
    """Pooled family ``family`` over ``runs`` (every run of the campaign that lists it)."""

    campaign: str
    family: str
    out_root: Path
    runs: tuple  # RunJob, in (configuration, seed) order
    profile: str | None = None  # None: the campaign's main profile (report.macros.main_profile)

    @property
    def node_name(self) -> str:
        """Folder of the node under ``_pooled/`` (:func:`~isac_cli.plugins.pooled_node_name`)."""
        return pooled_node_name(self.family, self.profile)

    @property
    def run_id(self) -> str:
        return f"{self.campaign}/_pooled/{self.node_name}"

    @property
    def node_dir(self) -> Path:
        return pooled_dir(self.out_root, self.campaign, self.node_name)

    def node_keys(self) -> dict[str, str]:
        return {}  # known once its runs are: computed in execute

    def resolved(self) -> "PooledJob":
        """The same node with absolute output roots (its own and its runs')."""
        return replace(self, out_root=Path(self.out_root).resolve(), runs=tuple(r.resolved() for r in self.runs))

    def _key(self, digests: dict[str, str]) -> str:
        fam = POOLED_FAMILIES.get(self.family)
        return canonical_hash({"node": f"pooled/{self.family}", "version": fam.version, "runs": digests})

    def _intact(self, key: str) -> bool:
        try:
            rec = read_node_record(self.node_dir)
            if rec.get("key") != key:
                return False
            for name in rec["artifacts"]:
                read_node_artifact(self.node_dir, rec, name)
        except IntegrityError:
            return False
        return True

    def execute(self, force: bool = False, fresh: frozenset = frozenset(), counts: dict | None = None) -> str:
        """"done" (computed), "skipped" (up to date) or "incomplete" (some run is not complete:
        one warning line; nothing written)."""
        from .executor import check_run, count_node

        missing = [j.run_id for j in self.runs if not check_run(j)[0]]
        if missing:
            warn(f"pooled family {self.family} of {self.campaign}: {len(missing)} of {len(self.runs)} run(s) not "
                 f"complete (e.g. {missing[0]}); not computed")
            return "incomplete"
        with file_lock(self.node_dir / ".lock"):
            runs = [load_verified_run(j.run_dir, j.run_id)[0] for j in self.runs]
            digests = {j.run_id: r.record[RECORD_HASH] for j, r in zip(self.runs, runs)}
            key = self._key(digests)
            if not force and self._intact(key):
                count_node(counts, "pooled", False)
                return "skipped"
            count_node(counts, "pooled", True)
            (self.node_dir / NODE_RECORD).unlink(missing_ok=True)
            with one_thread():
                res = POOLED_FAMILIES.get(self.family).compute(runs)
            blobs = {"rows": parquet_bytes(rows_frame(res.rows))}
            blobs.update({t: parquet_bytes(df.reset_index(drop=True)) for t, df in sorted(res.tables.items())})
            for old in self.node_dir.glob("*.parquet"):
                if old.stem not in blobs:
                    with contextlib.suppress(OSError):
                        old.unlink()
            for name, data in blobs.items():
                write_bytes(data, self.node_dir / f"{name}.parquet")
            rec = {"campaign": self.campaign, "family": self.family, "key": key,
                   **({} if self.profile is None else {"profile": self.profile}),
                   "version": POOLED_FAMILIES.get(self.family).version, "runs": digests,
                   "artifacts": {n: bytes_hash(b) for n, b in blobs.items()}}
            write_yaml({RECORD_HASH: record_digest(rec), **rec}, self.node_dir / NODE_RECORD)
        return "done"


def plan_pooled(campaign, out_root: Path) -> list[PooledJob]:
    """One :class:`PooledJob` per pooled family any configuration of ``campaign`` lists and per
    impairment profile, over every run (configuration x seed) of that profile whose configuration
    lists it: a campaign with profile twins pools each profile on its own."""
    from .executor import plan

    families()
    jobs = plan(campaign, out_root)
    names = sorted({f for j in jobs for f in j.cfg.metrics.families if f in POOLED_FAMILIES})
    profiles = {c.impairments.profile for c in campaign.configs.values()}
    main = main_profile(profiles)
    out = []
    for name in names:
        for prof in sorted(profiles):
            sel = sorted((j for j in jobs if name in j.cfg.metrics.families and j.cfg.impairments.profile == prof),
                         key=lambda j: (j.configuration, j.seed))
            if sel:
                out.append(PooledJob(campaign.name, name, Path(out_root), tuple(sel), None if prof == main else prof))
    return out


def run_pooled(campaign, out_root: Path, force: bool = False, log=None) -> dict[str, str]:
    """Compute (in this process) every pooled node of ``campaign``; ``{node id: status}``."""
    log = log or (lambda m: print(m, file=sys.stderr, flush=True))
    return {j.run_id: j.execute(force) for j in plan_pooled(campaign, out_root)}
