"""The ``isac`` command line: run campaigns, validate manifests, benchmark the sensing stage."""

from __future__ import annotations

import contextlib
import errno
import functools
import inspect
import math
import os
import sys
import time
from pathlib import Path
from typing import Optional

import typer


def _reflowed(doc: str | None) -> str | None:
    """A command's docstring as its ``--help`` text: each paragraph one line, for the help
    formatter to wrap at the terminal's width (typer's rich formatter keeps a docstring's own line
    breaks after the first paragraph, so an 80-column terminal broke every 100-column line in two)."""
    if doc is None:
        return None
    paragraphs = inspect.cleandoc(doc).split("\n\n")
    return "\n\n".join(" ".join(ln.strip() for ln in p.splitlines()) for p in paragraphs)


def _flags_without_a_type() -> None:
    """A flag (``--force``, ``--help``) takes no value, so its help row shows no ``<bool>`` type
    column (typer's rich formatter prints one for every option; its plain one skips flags)."""
    option = getattr(getattr(typer, "core", None), "TyperOption", None)
    shown = getattr(option, "display_type_rich", None)
    if shown is None or getattr(shown, "_isac_flags", False):
        return

    def display_type_rich(self, ctx):
        return None if getattr(self, "is_flag", False) else shown(self, ctx)

    display_type_rich._isac_flags = True
    option.display_type_rich = display_type_rich


_flags_without_a_type()


class _Typer(typer.Typer):
    """The app's Typer: every command's file-system errors (a full disk, a read-only or missing
    directory, a path through a file, a file-size limit) are one line naming the path, exit 2;
    the atomic writes have left nothing half written. Its help text is the docstring, reflowed
    (:func:`_reflowed`)."""

    def command(self, *args, **kwargs):
        def wrap(fn):
            deco = super(_Typer, self).command(*args, **{"help": _reflowed(fn.__doc__), **kwargs})

            @functools.wraps(fn)
            def guarded(*a, **k):
                try:
                    return fn(*a, **k)
                except OSError as exc:
                    if exc.errno is None:  # not a file-system error (e.g. a socket's own message)
                        raise
                    where = exc.filename or "(output)"
                    typer.echo(f"error: {where}: {exc.strerror or exc} (errno {errno.errorcode.get(exc.errno, exc.errno)})",
                               err=True)
                    raise typer.Exit(2)

            return deco(guarded)

        return wrap


app = _Typer(add_completion=False, no_args_is_help=True,
                  help="UL-SRS bistatic ISAC reproduction pipeline: channel -> gNB sensing -> xApp tracker.")

OUT_DEFAULT = Path("outputs")
MAX_PARALLEL = 16  # isac live --parallel: runs sharing one CPI period


def _fail(msg: str, code: int = 2):
    typer.echo(msg, err=True)
    raise typer.Exit(code)


def _check_cfar_backend():
    """``$ISAC_CFAR_BACKEND`` (the OS-CFAR implementation; same decisions either way) before a
    command that runs the sensing stage starts anything: one line, exit 2."""
    from .phy.cfar import BACKEND_ENV, os_kernel, os_backend

    try:
        os_backend()
        if os.environ.get(BACKEND_ENV) == "numba":  # asked for explicitly: it must load
            os_kernel(None)
    except (ValueError, RuntimeError) as exc:
        _fail(f"error: {exc}")


ALLOW_OUTSIDE = typer.Option(False, "--allow-outside", help="Let extends: and scene: read files outside the "
                             "manifest's folder and the project tree.")


#: the numbers-file templates beside the package (a source tree or an editable install)
PROJECT_TEMPLATES = Path(__file__).resolve().parents[1] / "templates"


def _templates(given: Path | None) -> Path:
    """``--templates`` as given; by default ``./templates`` where the current directory has one
    (a project checkout), else the project's own, so the commands work from any directory."""
    if given is not None:
        return given
    here = Path("templates")
    return here if here.is_dir() or not PROJECT_TEMPLATES.is_dir() else PROJECT_TEMPLATES


def _load(manifest: Path, allow_outside: bool = False):
    from .campaign.manifest import ManifestError, load_campaign  # here, so `isac --help` imports no numpy

    try:
        return load_campaign(manifest, allow_outside=allow_outside)
    except ManifestError as exc:
        _fail(f"error: {exc}")


@app.command()
def validate(
    manifests: list[Path] = typer.Argument(..., help="Campaign manifest YAML files."),
    allow_outside: bool = ALLOW_OUTSIDE,
    show: bool = typer.Option(False, "--show", help="Print each resolved manifest (extends merged) as YAML; "
                                                    "the status lines become YAML comments."),
):
    """Check manifests; print an ok line and each run's cost estimate per file, exit 2 on the first bad one.

    Estimate per configuration: CPIs, pairs, range-Doppler map size, peak memory and time of one
    run on one core; then the campaign's total (before reuse of cached stages) and the peak of a
    run process, which keeps several scenarios' echoes across runs; for several files, the same
    for an `isac run` of all of them.
    """
    import yaml

    from .campaign.checks import estimate_cost, format_bytes, format_seconds, machine_memory_bytes, process_peak_bytes

    everything: list = []  # (configuration, cost, scene) of every file: `isac run` of them shares one pool
    total_all = 0.0
    loaded: list = []
    for i, m in enumerate(manifests):
        c = _load(m, allow_outside)
        loaded.append(c)
        seeds = len(c.header.seeds)
        lines = [f"ok: {m}: campaign {c.name}, {len(c.configs)} configuration(s) x {seeds} seed(s)"]
        costs = {name: estimate_cost(cfg) for name, cfg in c.configs.items()}
        runs = [(c.configs[name], cost, c.scene) for name, cost in costs.items()]
        everything += runs
        for name, cost in costs.items():
            lines.append(f"  estimate {name}: {cost.summary()}")
        total_s = sum(cost.seconds for cost in costs.values()) * seeds
        total_all += total_s
        # a worker runs many configurations in turn and keeps several scenarios' echoes
        peak = process_peak_bytes(runs)
        mem = machine_memory_bytes()
        lines.append(f"  estimate total: {len(costs) * seeds} run(s), ~{format_seconds(total_s)} on one core "
                     f"(before cached-stage reuse), peak ~{format_bytes(peak)} per run process"
                     + (f" of {format_bytes(mem)}" if mem else ""))
        if show:
            if i:
                typer.echo("---")
            typer.echo("\n".join(f"# {ln}" for ln in lines))
            typer.echo(yaml.safe_dump(c.raw, sort_keys=False, allow_unicode=True).rstrip("\n"))
        else:
            typer.echo("\n".join(lines))
    twice = _repeated_campaign(manifests, loaded)
    if twice:  # each file is valid alone; `isac run` of both refuses the pair
        f, name, first = twice
        typer.echo(f"warning: {f}: campaign {name!r} is also the campaign of {first}; one `isac run` "
                   "of both is refused (their runs would land in one directory)", err=True)
    if len(manifests) > 1:  # one `isac run` of all of them: its workers take runs of every file
        line = (f"estimate over the {len(manifests)} files: ~{format_seconds(total_all)} on one core, peak "
                f"~{format_bytes(process_peak_bytes(everything))} per run process")
        typer.echo(f"# {line}" if show else line)


def _probe_listen(option: str, host: str, port: int) -> None:
    """One line naming ``option``, exit 2, unless (host, port) can be listened on now (checked
    before any process starts or any run directory is touched; port 0 is any free port)."""
    import socket

    try:
        socket.create_server((host, port)).close()
    except OSError as exc:
        _fail(f"error: {option} {host}:{port}: cannot listen there ({exc.strerror or exc})")


@contextlib.contextmanager
def _term_as_interrupt():
    """Inside the block SIGTERM raises KeyboardInterrupt in the main thread, so a command that
    starts processes stops them on `kill` as on Ctrl-C; the previous handler is restored after."""
    import signal

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _check_selection(files, camps, configuration, seed) -> None:
    """``--config`` / ``--seed`` values that name nothing in any of ``camps`` (a typo) and campaign
    names given twice (their runs would land in one directory): one line each, exit 2."""
    names = sorted({n for c in camps for n in c.configs})
    seeds = sorted({s for c in camps for s in c.header.seeds})
    where = ", ".join(str(f) for f in files)
    for x in configuration or []:
        if x not in names:
            _fail(f"error: {where}: --config: got {x!r}; expected one of {names}")
    for x in seed or []:
        if x not in seeds:
            _fail(f"error: {where}: --seed: got {x}; expected one of {seeds}")
    twice = _repeated_campaign(files, camps)
    if twice:
        f, name, first = twice
        _fail(f"error: {f}: campaign: got {name!r}, also the campaign of {first}; expected distinct "
              "campaign names (runs land in outputs/runs/<campaign>/)")


def _repeated_campaign(files, camps) -> tuple[Path, str, Path] | None:
    """(file, campaign name, the earlier file of that name) of the first campaign given twice."""
    seen: dict[str, Path] = {}
    for f, c in zip(files, camps):
        if c.name in seen:
            return f, c.name, seen[c.name]
        seen[c.name] = f
    return None


def _select_runs(manifest: Path, c, configuration, seed) -> list[tuple[str, int]]:
    """The (configuration, seed) pairs of ``c`` that ``--config`` / ``--seed`` select (each value checked)."""
    _check_selection([manifest], [c], configuration, seed)
    return [(conf, s) for conf, s in c.runs() if (not configuration or conf in configuration)
            and (not seed or s in seed)]


@app.command()
def run(
    manifests: list[Path] = typer.Argument(..., help="Campaign manifest YAML files."),
    allow_outside: bool = ALLOW_OUTSIDE,
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root (runs/ and cache/ go below it)."),
    jobs: int = typer.Option(0, "--jobs", "-j", min=0, help="Worker processes (>= 0); 0 = all cores."),
    force: bool = typer.Option(False, "--force", help="Recompute completed runs and cached stages."),
    configuration: Optional[list[str]] = typer.Option(None, "--config", "-c", help="Only these configurations."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Only these seeds."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", help="Run on Dask (extra `dask`): a scheduler address (tcp://host:8786; --out on a "
                                  "shared filesystem) or `local` (a LocalCluster of --jobs workers, default 2)."),
):
    """Expand configurations x seeds into runs and execute every node (completed ones are skipped).

    Per run: truth, sensing, tracking, then one node per metric family or study the manifest
    lists; per campaign, its pooled (campaign-level) families once every run it reads is
    complete. Every node is cached under a hash of its inputs; runs that differ only in the
    output stage and sensing share one channel emulation. Progress is shown per node kind.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    _check_cfar_backend()
    from .campaign.executor import plan, run_jobs
    from .campaign.pooled import plan_pooled

    if scheduler is not None:
        try:
            from .campaign import dask_executor
        except ImportError:
            _fail("error: --scheduler needs the dask extra: pip install 'isac[dask]'")

    if out.exists() and not out.is_dir():
        _fail(f"error: --out {out}: not a directory; expected the output root (runs/ and cache/ go below it)")
    camps = [_load(m, allow_outside) for m in manifests]
    _check_selection(manifests, camps, configuration, seed)
    jobs_list = []
    for c in camps:
        for j in plan(c, out):
            if configuration and j.configuration not in configuration:
                continue
            if seed and j.seed not in seed:
                continue
            jobs_list.append(j)
    if not jobs_list:
        _fail("error: no runs selected (check --config / --seed)")
    num_runs = len(jobs_list)
    selected = {j.campaign for j in jobs_list}
    jobs_list += [pj for c in camps if c.name in selected for pj in plan_pooled(c, out)]
    t0 = time.perf_counter()
    counts = {"done": 0, "skipped": 0}
    pooled = {"done": 0, "skipped": 0, "incomplete": 0}
    nodes: dict[str, list[int]] = {}
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  transient=False, disable=not sys.stderr.isatty()) as prog:
        tasks = {"run": prog.add_task("runs", total=num_runs)}
        if len(jobs_list) > num_runs:
            tasks["pooled"] = prog.add_task("pooled nodes", total=len(jobs_list) - num_runs)

        def on_nodes(c):
            for kind, (a, b) in c.items():
                n = nodes.setdefault(kind, [0, 0])
                n[0] += a
                n[1] += b

        def on_done(job, status):
            kind = "run" if hasattr(job, "seed") else "pooled"
            (counts if kind == "run" else pooled)[status] += 1
            done = ", ".join(f"{k} {v[0]}" for k, v in nodes.items() if v[0])
            prog.update(tasks[kind], advance=1, description=f"{'runs' if kind == 'run' else 'pooled nodes'} "
                                                            f"[{job.run_id}] computed: {done or '-'}")

        try:
            if scheduler is None:
                run_jobs(jobs_list, jobs or os.cpu_count(), force, on_done, on_nodes)
            else:
                try:
                    client, cluster = dask_executor.connect(scheduler, jobs or 2)
                except (OSError, TimeoutError, ValueError) as exc:
                    why = (str(exc) or type(exc).__name__).splitlines()[0]
                    _fail(f"error: --scheduler {scheduler}: cannot connect ({why})")
                try:
                    dask_executor.run_jobs(jobs_list, scheduler, force, on_done, client=client, on_nodes=on_nodes)
                finally:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        except KeyboardInterrupt:
            # pending runs cancelled, workers stopped; artifacts are atomic and run.yaml comes last,
            # so an interrupted run is simply incomplete (the next `isac run` computes it)
            prog.stop()
            typer.echo(f"interrupted: {counts['done']} run(s) computed, {counts['skipped']} skipped; "
                       f"{num_runs - counts['done'] - counts['skipped']} left incomplete", err=True)
            raise typer.Exit(130)
    order = ("truth", "sensing", "tracking", "metrics", "study", "pooled")
    tally = "; ".join(f"{k} {nodes[k][0]} computed / {nodes[k][1]} reused" for k in order if k in nodes)
    extra = (f"; pooled nodes: {pooled['done']} computed, {pooled['skipped']} up to date"
             + (f", {pooled['incomplete']} waiting for runs" if pooled["incomplete"] else "")) if sum(pooled.values()) else ""
    if tally:
        typer.echo(f"nodes: {tally}")
    typer.echo(f"{counts['done']} run(s) computed, {counts['skipped']} skipped{extra} in "
               f"{time.perf_counter() - t0:.1f} s; artifacts under {out / 'runs'}")


@app.command()
def aggregate(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding runs/.")):
    """Gather every run's stored metric rows into tidy tables: <out>/metrics/{metrics,summary}.{parquet,csv}.

    Nothing is computed: the family nodes of `isac run` stored their rows with each run; every
    record and file read is checked against its sha256.
    """
    from .campaign.store import IntegrityError
    from .report.aggregate import write_tables

    runs = out / "runs"
    if not runs.is_dir() or not any(p.is_dir() for p in runs.iterdir()):
        _fail(f"error: {runs}: no runs found (run `isac run` first)")
    t0 = time.perf_counter()
    try:  # every artifact is checked against its run.yaml; the hashes read go to metrics/inputs.yaml
        t, s = write_tables(out, out / "metrics", warn=lambda m: typer.echo(f"warning: {m}", err=True))
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    n = t[["campaign", "configuration", "seed"]].drop_duplicates().shape[0] if len(t) else 0
    typer.echo(f"{n} run(s) and pooled node(s), {len(t)} metric rows -> {out / 'metrics'} "
               f"in {time.perf_counter() - t0:.1f} s")


@app.command("render-tex")
def render_tex(
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/."),
    templates: Optional[Path] = typer.Option(None, "--templates", help="Folder of *.tex.j2 templates, beside the "
                                             "families' own (default: ./templates if present, else the project's)."),
    allow_missing: bool = typer.Option(False, "--allow-missing", help="Exit 0 even if some macros are undetermined "
                                       "(otherwise exit 1; the files are written either way)."),
    profile: str = typer.Option("testbed", "--profile", help="Impairment profile to render (ideal | testbed, or a "
                                "cand_* candidate): each macro family reads its configuration's twin under it "
                                "where the campaign runs one."),
):
    """Fill the numbers files (<out>/tex/: the paper's and the families') from the aggregated metrics."""
    from .campaign.store import IntegrityError
    from .report.aggregate import read_metrics
    from .report.render import render_all

    templates = _templates(templates)
    if not templates.is_dir():
        _fail(f"error: {templates}: template folder not found")
    from .plugins import FamilyError, load_families, template_dirs

    try:
        load_families()  # every family's macro families (and template folders)
    except FamilyError as exc:
        _fail(f"error: {exc}")
    if not any(any(d.glob("*.tex.j2")) for d in [templates, *template_dirs()]):
        _fail(f"error: --templates {templates}: no *.tex.j2 templates in it, nor in any family's folder")
    mfile = out / "metrics" / "metrics.parquet"
    if not mfile.exists():
        _fail(f"error: {mfile}: not found (run `isac aggregate` first)")
    try:  # exactly what `isac aggregate` wrote (its metrics/inputs.yaml); the hashes go to tex/inputs.yaml
        tidy, configs, read = read_metrics(out / "metrics")
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    from .config.scenario import impairment_profiles

    if profile not in impairment_profiles():
        _fail(f"error: --profile: got {profile!r}; expected one of {impairment_profiles()}")
    from .report.render import TemplateError

    used: dict = {}
    provenance: dict = {}
    try:
        written, missing = render_all(tidy, [templates, *template_dirs()], out / "tex", configs, inputs=read,
                                      profile=profile, used=used, provenance=provenance)
    except TemplateError as exc:
        _fail(f"error: {exc}")
    for w in written:
        typer.echo(f"wrote {w}")
    other = sorted(f"{n} ({p})" for n, (_, p) in used.items() if p not in (profile, "-"))
    typer.echo(f"profile {profile}: {sum(p == profile for _, p in used.values())} macro family(ies)"
               + (f"; no {profile} configuration, rendered as run: {', '.join(other)}" if other else ""))
    if missing:
        typer.echo(f"{len(missing)} macro(s) not determined by any run: {' '.join(missing)}", err=True)
        # the campaigns those macros read that have no runs under --out: what would fill them
        ran = set(tidy.campaign) if len(tidy) else set()
        absent = sorted({src.campaign for m in missing for src in provenance.get(m, ()) if src.campaign not in ran})
        if absent:
            typer.echo(f"  they read campaign(s) with no runs in {out / 'runs'}: {', '.join(absent)} "
                       f"(isac run campaigns/<name>.yaml, then aggregate)", err=True)
        if not allow_missing:
            raise typer.Exit(1)


@app.command()
def figures(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding runs/.")):
    """Draw every family's figures (PDF and PNG; the paper's and beyond) into <out>/figures/."""
    from .report.figures import make_figures

    if not (out / "runs").is_dir():
        _fail(f"error: {out / 'runs'}: no runs found (run `isac run` first)")
    from .campaign.store import IntegrityError

    try:  # runs are read hash-verified, as aggregate reads them
        files = make_figures(out, log=lambda m: typer.echo(m, err=True))
    except (FileNotFoundError, IntegrityError) as exc:
        _fail(f"error: {exc}")
    for f in files:
        typer.echo(f"wrote {f}")


@app.command()
def bench(repeat: int = typer.Option(20, min=1, help="Timed repetitions (min and median reported; >= 1)."),
          part: str = typer.Option("all", "--part", help="all, sensing (the gated / full map in detail) or stages "
                                   "(every stage beside its floor).")):
    """Time every stage against the floor of its own work (channel, sensing, OS-CFAR, codec, tracker, metrics).

    Stage and floor run in alternation; each line gives both medians, the per-round ratio's
    min / median / max and, where the stage has one, whether the median meets its target.
    """
    from .bench import sensing_bench

    _check_cfar_backend()
    if part not in ("all", "sensing", "stages"):
        _fail(f"error: --part: got {part!r}; expected all, sensing or stages")
    if part in ("all", "stages"):
        from .bench.stages import stage_bench

        sb = stage_bench(max(5, repeat // 2))
        typer.echo(f"stages beside their floors, {sb['repeat']} rounds in alternation (load average "
                   f"{sb['load_before']:.2f} before, {sb['load_after']:.2f} after):")
        for row in sb["rows"]:
            tgt = "" if row["target"] is None else (f"; target <= {row['target']:g}: "
                                                    f"{'MET' if row['met'] else 'NOT MET'}")
            if row["abs_target_ms"] is not None:
                tgt = (f"; step median {row['unit_median_ms']:.2f} ms, mean {row['per_unit_ms']:.2f} ms "
                       f"({row['num_units']} CPIs, births included), target median <= "
                       f"{row['abs_target_ms']:g} ms: {'MET' if row['met'] else 'NOT MET'}")
            typer.echo(f"  {row['name']:20s} stage {row['stage_ms']:8.2f} ms  floor {row['floor_ms']:8.2f} ms  "
                       f"ratio min {row['ratio_min']:.2f} / median {row['ratio_median']:.2f} / max "
                       f"{row['ratio_max']:.2f}{tgt}")
            typer.echo(f"  {'':20s} floor: {row['floor_def']}")
        judged = [row for row in sb["rows"] if row["met"] is not None]
        missed = [row["name"] for row in judged if not row["met"]]
        typer.echo(f"targets: {len(judged) - len(missed)} of {len(judged)} met at the median (ratio, or time per CPI)"
                   + (f" (not met: {', '.join(missed)})" if missed else ""))
        if part == "stages":
            return
    r = sensing_bench(repeat)

    def ms(s):
        return f"min {s['min_ms']:.2f} / median {s['median_ms']:.2f} ms"

    def ratio(q):
        return f"min {q['min']:.2f} / median {q['median']:.2f}"

    shape = f"{r['num_ports']} ports x {r['num_occasions']} occasions x {r['num_tones']} tones"
    typer.echo(f"per-CPI times over {r['repeat']} repeats ({shape}):")
    typer.echo(f"full map   floor (range IDFT {r['num_range_bins']} + Doppler DFT {r['num_doppler_bins']} "
               f"on all {r['num_range_bins']} bins): {ms(r['full_floor'])}")
    typer.echo(f"full map   stage ({r['num_range_bins']} x {r['num_doppler_bins']} map): {ms(r['full_stage'])}; "
               f"ratio to its floor {ratio(r['full_ratio'])}")
    typer.echo(f"gated map  floor (pruned range DFT [tone x {r['gated_bins']} bins] matrix product + Doppler DFT "
               f"{r['num_doppler_bins']} on those {r['gated_bins']} bins): {ms(r['gated_floor'])}")
    typer.echo(f"gated map  stage (default, sensing.gated_map): {ms(r['gated_stage'])}; "
               f"ratio to its floor {ratio(r['gated_ratio'])}")
    typer.echo(f"  (reference, not a floor: the same bins by the {r['num_range_bins']}-point IFFT + gated Doppler DFT "
               f"{ms(r['gated_fft'])}; stage / that {ratio(r['gated_stage_over_gated_fft'])})")
    parts = r["parts"]
    typer.echo(f"  of which: CFO estimate + clutter vectors (full tones) {ms(parts['cleanup'])}; gated map "
               f"(pruned DFT, deflation projection, Doppler DFT with the CFO folded in, |X|^2; it includes the "
               f"former) {ms(parts['gated_map'])}; OS-CFAR {ms(parts['gated_cfar'])}")
    typer.echo(f"  OS-CFAR backend: {r['os_backend']} ($ISAC_CFAR_BACKEND; same decisions either way)")
    if r["numpy_stage"]:
        typer.echo(f"  (reference: the stage on the numpy OS-CFAR {ms(r['numpy_stage'])}; ratio to the floor "
                   f"{ratio(r['numpy_ratio'])})")
    typer.echo(f"  (reference: warm caches, each back to back: floor {ms(r['warm_floor'])}, stage "
               f"{ms(r['warm_stage'])}; ratio {ratio(r['warm_ratio'])})")
    verdict = "MET" if r["target_met"] else "NOT MET"
    typer.echo(f"target: gated stage <= {r['target_ratio']:g} x its own floor (median ratio): {verdict} "
               f"(median {r['gated_ratio']['median']:.2f}, min {r['gated_ratio']['min']:.2f})")
    typer.echo(f"gated report = full-map report (same cells, {r['num_detections']} detection(s)): "
               f"{r['gated_same_cells_as_full']}")
    typer.echo(f"OS-CFAR on {r['cells']} gated cells: {ms(r['os_cfar'])}; "
               f"scipy.ndimage rank filter: {ms(r['ndimage_os'])}")
    typer.echo(f"  ratio ndimage / OS-CFAR (medians): {r['ndimage_over_os']:.1f} (target >= 10); "
               f"identical detections: {r['identical_detections']}")


@app.command()
def compare(
    reference: Path = typer.Option(..., "--reference", help="Folder of reference numbers files (*.tex), e.g. the paper's."),
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding tex/ (from render-tex)."),
    rel_tol: float = typer.Option(0.1, "--rel-tol", help="Relative tolerance; the tolerance is max(2 sd, rel_tol |ref|)."),
    fmt: str = typer.Option("markdown", "--format", help="markdown or csv."),
):
    """Compare <out>/tex/ with reference numbers files macro by macro (value, difference, within tolerance)."""
    from .report.compare import compare as cmp_rows, read_numbers, to_csv, to_markdown

    for d in (reference, out / "tex"):
        if not d.is_dir():
            _fail(f"error: {d}: not a folder of numbers files")
    if fmt not in ("markdown", "csv"):
        _fail(f"error: --format: got {fmt!r}; expected markdown or csv")
    if not math.isfinite(rel_tol) or rel_tol < 0:
        _fail(f"error: --rel-tol: got {rel_tol}; expected a finite number >= 0")
    rows = cmp_rows(read_numbers(reference), read_numbers(out / "tex"), rel_tol)
    typer.echo((to_csv if fmt == "csv" else to_markdown)(rows), nl=False)


@app.command()
def live(
    manifest: Path = typer.Argument(..., help="Campaign manifest YAML file."),
    allow_outside: bool = ALLOW_OUTSIDE,
    configuration: Optional[list[str]] = typer.Option(None, "--config", "-c", help="Only these configurations."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Only these seeds."),
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root (runs/ goes below it, as for `isac run`)."),
    pace: str = typer.Option("radio", "--pace", help="radio (one CPI per T_CPI = 640 ms), max, or a period in seconds (0 to 3600)."),
    transport: str = typer.Option("auto", "--transport", help="e2 (RIC INDICATIONs via the RIC), queue (direct "
                                                              "gNB -> xApp path), both (tracker fed by E2), or auto: "
                                                              "the one a configuration is named for (e2, queue, both "
                                                              "and their profile twins), else e2."),
    payload: str = typer.Option("plain", "--payload", help="E2SM-SENS payload: plain (SM-SENS report) or asn1."),
    store: str = typer.Option("sqlite", "--store", help="Track store: sqlite (in the run directory), sqlite:///PATH or redis://HOST:PORT/DB."),
    dashboard: Optional[str] = typer.Option(None, "--dashboard", help="Also serve the dashboard at HOST:PORT "
                                                                      "(kept up after the run until Ctrl-C)."),
    c2: Optional[list[str]] = typer.Option(None, "--c2", help="Also send the tracks to this C2 sink "
                                                              "(sapient://HOST:PORT or asterix://HOST:PORT; repeatable)."),
    parallel: int = typer.Option(1, "--parallel", min=1, max=MAX_PARALLEL,
                                 help="Run up to N of the selected runs at once, in rounds of nearly equal size, "
                                      "each run of a round in its own share of the CPI period: all start up first, "
                                      "then every stream starts on one common epoch, so they share the host only "
                                      "where one run's per-CPI work exceeds its slot (warned, and counted in its "
                                      "record). Needs a paced stream and a store per run."),
):
    """Run the live sensing plane: gNB, RIC relay and xApp processes on loopback sockets (extra `live`).

    Each selected (configuration, seed) runs in turn (or --parallel at once, time-slotted) and
    lands where `isac run` puts it, with the same artifacts plus latency.parquet; a configuration
    named e2, queue or both runs with that transport.
    """
    _check_cfar_backend()
    try:
        from .live.supervisor import LiveError, check_options, parse_listen, probe_store, run_live
        from .live import e2ap, e2sm

        e2ap.codec()
        e2sm.spec()
    except ImportError as exc:
        _fail(f"error: isac live needs the live extra: pip install 'isac[live]' ({exc.name} missing)")
    try:
        check_options("e2" if transport == "auto" else transport, pace, payload, store)
        if dashboard:
            _probe_listen("--dashboard", *parse_listen(dashboard))
        probe_store(store)
    except LiveError as exc:
        _fail(f"error: {exc}")
    from .config.c2 import parse_sink_url

    for url in c2 or []:
        try:
            parse_sink_url(url)
        except ValueError as exc:
            _fail(f"error: --c2: {exc}")
    c = _load(manifest, allow_outside)
    runs = _select_runs(manifest, c, configuration, seed)
    if dashboard and len(runs) > 1:
        _fail(f"error: --dashboard shows one run; {len(runs)} selected (pick one with -c and -s)")
    from .live.proc import TRANSPORTS

    transports = {}
    for conf, _ in runs:
        named = conf.split("_")[0]  # a profile twin (e2_testbed) keeps its base's transport
        t = transports[conf] = (named if named in TRANSPORTS else "e2") if transport == "auto" else transport
        if c.configs[conf].cells and t != "e2":
            _fail(f"error: --transport {t}: configuration {conf!r} has {1 + len(c.configs[conf].cells)} "
                  "cells, which stream over E2 only (one E2 node per cell); the direct queue serves one gNB")
        if named in TRANSPORTS and named != t:
            _fail(f"error: configuration {conf!r} is named for a transport; run it with --transport {named} "
                  f"(got --transport {t})")
    from .live.supervisor import LiveRun, check_group, run_parallel

    say = lambda m: typer.echo(m, err=True)  # noqa: E731
    groups = []  # --parallel: rounds of nearly equal size (5 runs, --parallel 4: 3 + 2), each checked now
    if parallel > 1 and len(runs) > 1:
        rounds = -(-len(runs) // parallel)
        size = -(-len(runs) // rounds)
        for k in range(0, len(runs), size):
            group = runs[k:k + size]
            try:
                g = [LiveRun(c, conf, s, out, transports[conf], pace, payload, store, None, say, c2,
                             slot=i, num_slots=len(group)) for i, (conf, s) in enumerate(group)]
                check_group(g)
            except LiveError as exc:
                _fail(f"error: {exc}")
            groups.append(g)
    with _term_as_interrupt():  # a SIGTERM stops the processes as Ctrl-C does, and says so
        try:
            for g in groups:
                run_parallel(g)
            for conf, s in ([] if groups else runs):
                run_live(c, conf, s, out, transport=transports[conf], pace=pace, payload=payload, store=store,
                         dashboard=dashboard, info=say, c2=c2)
        except LiveError as exc:
            _fail(f"error: live: {exc}", 1)
        except KeyboardInterrupt:
            raise typer.Exit(130)
    from .campaign.pooled import plan_pooled

    for pj in plan_pooled(c, out):  # the campaign's pooled nodes, once all its runs are complete
        if pj.execute() == "done":
            typer.echo(f"live: pooled node {pj.run_id} computed", err=True)


@app.command()
def dashboard(
    run_dir: Path = typer.Option(..., "--run", help="A run directory (live or batch) to play back, or a live "
                                                    "run to follow."),
    listen: str = typer.Option("127.0.0.1:8000", "--listen", help="HOST:PORT to serve on (port 0: any free)."),
    store: Optional[str] = typer.Option(None, "--store", help="Read this store (redis://HOST:PORT/DB) instead of "
                                                              "the run directory's live.sqlite."),
    follow: bool = typer.Option(False, "--follow", help="Follow the newest CPI (a run still being written)."),
):
    """Serve the dashboard of a run (extra `live`): map, error series, parameters, playback; Ctrl-C stops."""
    try:
        from .live.dashboard import open_source, serve
        from .live.supervisor import LiveError, parse_listen
        import fastapi  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as exc:
        _fail(f"error: isac dashboard needs the live extra: pip install 'isac[live]' ({exc.name} missing)")
    try:
        host, port = parse_listen(listen.replace("--dashboard", "--listen"))
    except LiveError as exc:
        _fail(f"error: {str(exc).replace('--dashboard', '--listen')}")
    if not run_dir.is_dir():  # never create a directory (and an empty store to wait on) for a typo
        _fail(f"error: --run {run_dir}: no such run directory")
    run_id = None
    if store:
        from .yamlio import load_yaml

        rec = load_yaml((run_dir / "run.yaml").read_text()) if (run_dir / "run.yaml").exists() else None
        if rec is None:
            _fail(f"error: {run_dir / 'run.yaml'}: needed to name the run in --store {store}")
        from .campaign.store import run_id as _run_id

        run_id = _run_id(rec["campaign"], rec["configuration"], rec["seed"])
    try:
        src = open_source(run_dir, store, run_id, live=follow)
    except (FileNotFoundError, OSError, ValueError) as exc:
        _fail(f"error: {exc}")
    except Exception as exc:  # StoreError: one line
        _fail(f"error: {exc}")
    try:
        serve(src, host, port, on_ready=lambda url: typer.echo(f"dashboard of {run_dir} at {url} (Ctrl-C to stop)",
                                                               err=True))
    except OSError as exc:
        _fail(f"error: --listen {listen}: {exc.strerror or exc}")


@app.command()
def export(
    run: Path = typer.Argument(..., help="A run directory (holding tracks.parquet), or a campaign manifest with -c/-s."),
    fmt: str = typer.Option(..., "--format", help="asterix062 (CAT062 data blocks, one per CPI) or sapient "
                                                  "(length-prefixed BSI Flex 335 v2.0 messages)."),
    dest: Path = typer.Option(..., "--out", help="File to write (atomically)."),
    configuration: Optional[str] = typer.Option(None, "--config", "-c", help="With a manifest: the configuration."),
    seed: Optional[int] = typer.Option(None, "--seed", "-s", help="With a manifest: the seed."),
    runs_out: Path = typer.Option(OUT_DEFAULT, "--runs", help="With a manifest: the output root holding runs/."),
    allow_outside: bool = ALLOW_OUTSIDE,
):
    """Write a batch run's tracks as a C2 stream: ASTERIX CAT062 or SAPIENT (extra `c2` for sapient)."""
    from .live.c2.export import FORMATS, ExportError, export_run

    if fmt not in FORMATS:
        _fail(f"error: --format: got {fmt!r}; expected one of {', '.join(FORMATS)}")
    if dest.is_dir():
        _fail(f"error: --out {dest}: is a directory; expected a file path")
    cfg = rid = None
    if run.is_file():
        from .campaign.store import run_dir, run_id

        c = _load(run, allow_outside)
        runs = _select_runs(run, c, None if configuration is None else [configuration], None if seed is None else [seed])
        if len(runs) != 1:
            _fail(f"error: {run}: {len(runs)} runs match; pick one with --config and --seed")
        (conf, s), = runs
        cfg, rid, run = c.configs[conf].c2, run_id(c.name, conf, s), run_dir(runs_out, c.name, conf, s)
    elif not run.is_dir():
        _fail(f"error: {run}: no such run directory or manifest")
    elif configuration is not None or seed is not None:
        _fail(f"error: {run}: a run directory already names its run; --config / --seed go with a manifest")
    try:
        n = export_run(run, fmt, dest, cfg, rid)
    except ImportError as exc:
        _fail(f"error: --format {fmt} needs the c2 extra: pip install 'isac[c2]' ({exc.name} missing)")
    except (ExportError, ValueError) as exc:
        _fail(f"error: {exc}")
    typer.echo(f"export: {n} bytes of {fmt} to {dest}", err=True)


@app.command("c2-stub")
def c2_stub(
    listen: str = typer.Option("127.0.0.1:0", "--listen", help="HOST:PORT to accept SAPIENT ASMs on (0: any free)."),
    log: Path = typer.Option(..., "--log", help="JSON-lines file: one line per message received (appended)."),
):
    """A minimal SAPIENT C2 node (extra `c2`): answers Registrations, validates and logs every message; Ctrl-C stops."""
    host, sep, port = listen.rpartition(":")
    if not sep or not host or not (port.isascii() and port.isdigit()) or int(port) > 65535:
        _fail(f"error: --listen {listen!r}: expected HOST:PORT, e.g. 127.0.0.1:5020")
    try:
        from .live.c2.stub import C2Stub
    except ImportError as exc:
        _fail(f"error: isac c2-stub needs the c2 extra: pip install 'isac[c2]' ({exc.name} missing)")
    if log.is_dir():
        _fail(f"error: --log {log}: is a directory; expected a file (JSON lines, appended)")
    where = log if log.exists() else log.parent
    if not where.exists():
        _fail(f"error: --log {log}: no such directory {where}; expected a file in an existing directory")
    if not os.access(where, os.W_OK):  # checked without creating the log (the stub may not bind)
        _fail(f"error: --log {log}: not writable; expected a file this user can append to")
    try:
        stub = C2Stub((host, int(port)), log).start()
    except OSError as exc:
        _fail(f"error: --listen {listen}: {exc.strerror or exc}")
    typer.echo(f"c2-stub: listening on {host}:{stub.port}, logging to {log} (Ctrl-C to stop)", err=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        stub.stop()


@app.command()
def claims(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/.")):
    """Test every family's qualitative claims on the aggregated metrics under each impairment profile.

    Prints the claims table (claim, test, holds / does not hold / not run per profile) and the
    tables families register beside it (the transit family's ideal-vs-testbed table); writes
    them to metrics/claims.{md,csv} and metrics/<table>.{md,csv}.
    """
    from .campaign.store import IntegrityError, write_text
    from .report.aggregate import read_metrics
    from .report.claims import claims_markdown, evaluate, report_tables, table_markdown

    try:
        tidy, configs, _ = read_metrics(out / "metrics")
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    ev = evaluate(tidy, configs)
    md = claims_markdown(ev)
    write_text(md, out / "metrics" / "claims.md")
    write_text(ev.to_csv(index=False), out / "metrics" / "claims.csv")
    typer.echo(md)
    for name, t in report_tables(tidy, configs).items():
        tmd = table_markdown(t)
        write_text(tmd, out / "metrics" / f"{name}.md")
        write_text(t.to_csv(index=False), out / "metrics" / f"{name}.csv")
        typer.echo(tmd, nl=False)
    counts = ev.groupby(["profile", "verdict"]).size()
    typer.echo("; ".join(f"{p}: " + ", ".join(f"{n} {v}" for v, n in counts[p].items()) for p in ev.profile.unique()))


@app.command()
def signatures(
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/."),
    profile: Optional[str] = typer.Option(None, "--profile", help="ideal or testbed (default: both)."),
    candidates: bool = typer.Option(False, "--candidates", help="Instead: score every candidate mechanism profile "
                                    "(ideal, testbed, cand_*) on the runs of campaigns/mechanisms_*.yaml (make "
                                    "mechanisms) and print the falsification table (metrics/falsification.{md,csv})."),
):
    """Evaluate the paper's statements about the testbed (a signatures file of quoted rows) on the aggregated metrics.

    Prints one row per statement and profile (holds / does not hold / not run, with the measured
    value, the expectation and the quote's file:line); writes metrics/signatures.{md,csv}.
    With --candidates, one column per candidate mechanism profile instead.
    """
    from .campaign.store import IntegrityError, write_text
    from .report.aggregate import read_metrics
    from .report.claims import PROFILES
    from .report.signatures import (SignatureError, evaluate_candidates, evaluate_signatures, falsification_markdown,
                                    signatures_markdown)

    if profile is not None and profile not in PROFILES:
        _fail(f"error: --profile {profile!r}: expected one of {', '.join(PROFILES)}")
    if candidates and profile is not None:
        _fail("error: --candidates scores every candidate profile; drop --profile")
    try:
        tidy, configs, _ = read_metrics(out / "metrics")
        if candidates:
            ev = evaluate_candidates(tidy, configs)
            md = falsification_markdown(ev)
            write_text(md, out / "metrics" / "falsification.md")
            write_text(ev.to_csv(index=False), out / "metrics" / "falsification.csv")
            typer.echo(md)
            return
        ev = evaluate_signatures(tidy, configs, (profile,) if profile else PROFILES)
    except (IntegrityError, SignatureError) as exc:
        _fail(f"error: {exc}")
    md = signatures_markdown(ev)
    write_text(md, out / "metrics" / "signatures.md")
    write_text(ev.to_csv(index=False), out / "metrics" / "signatures.csv")
    typer.echo(md)
    counts = ev.groupby(["profile", "verdict"]).size()
    typer.echo("; ".join(f"{p}: " + ", ".join(f"{n} {v}" for v, n in counts[p].items()) for p in ev.profile.unique()))


@app.command()
def report(
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/, figures/, runs/."),
    templates: Optional[Path] = typer.Option(None, "--templates", help="Folder of *.tex.j2 templates (default: "
                                             "./templates if present, else the project's)."),
    reference: Optional[Path] = typer.Option(None, "--reference", help="A folder of reference numbers files (*.tex), "
                                             "e.g. the paper's: shown beside ours with the tolerance verdict."),
    rel_tol: float = typer.Option(0.1, "--rel-tol", help="Relative tolerance of the reference comparison; the "
                                  "tolerance is max(2 sd, rel_tol |ref|)."),
):
    """Write <out>/report/index.html and report.md: every table, figure and claim, ideal and testbed side by
    side, each number linked to the runs behind it (reads only what earlier commands wrote)."""
    from .campaign.store import IntegrityError
    from .plugins import FamilyError, template_dirs
    from .report.html import ReportError, write_report
    from .report.render import TemplateError

    try:
        files = write_report(out, [_templates(templates), *template_dirs()], reference, rel_tol)
    except (IntegrityError, TemplateError, ReportError, FamilyError) as exc:
        _fail(f"error: {exc}")
    typer.echo(f"wrote {len(files)} file(s); open {out / 'report' / 'index.html'}")


calibrate_app = _Typer(no_args_is_help=True, help="The calibrations: a candidate mechanism's parameter (onto the rank-1 echo-cell SNR, or onto the bearing-error correlation), the CFAR offset.")
app.add_typer(calibrate_app, name="calibrate")


@calibrate_app.command("jitter")
def calibrate_jitter(
    manifest: Path = typer.Argument(..., help="Campaign manifest holding the configuration to calibrate."),
    allow_outside: bool = ALLOW_OUTSIDE,
    configuration: str = typer.Option(..., "--config", "-c", help="The configuration (its other impairments held)."),
    target_snr_db: float = typer.Option(17.0, "--target-snr-db", help="Median echo-cell SNR to reach, in dB (the "
                                        "paper's rank-1 value, App. Detector characterization)."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Seeds (default: the manifest's first three)."),
    every: int = typer.Option(1, "--every", help="Use every n-th CPI (1: all)."),
    field: str = typer.Option("timing_jitter_sigma_s", "--field", help="The mechanism parameter to bisect: "
                              "timing_jitter_sigma_s (cand_jitter's), or another candidate's: phase_noise_sigma_deg, "
                              "cfo_jitter_sigma_hz, sampling_clock_offset_ppm, static_return_loss_db."),
):
    """Bisect one mechanism parameter (default: the per-occasion timing jitter) onto a target echo-cell SNR."""
    from .families.testbed.calibration import CALIBRATABLE, calibrate_jitter_sigma_s, calibrate_mechanism

    _check_cfar_backend()
    c = _load(manifest, allow_outside)
    if configuration not in c.configs:
        _fail(f"error: --config: got {configuration!r}; expected one of {sorted(c.configs)}")
    if every < 1:
        _fail(f"error: --every: got {every}; expected an integer >= 1")
    if not math.isfinite(target_snr_db):
        _fail(f"error: --target-snr-db: got {target_snr_db}; expected a finite SNR in dB")
    seeds = list(seed or c.header.seeds[:3])
    cfg = c.configs[configuration]
    cpis = range(0, int(cfg.resolved_num_cpi), every)
    if field not in CALIBRATABLE:
        _fail(f"error: --field: got {field!r}; expected one of {sorted(CALIBRATABLE)}")

    def step(v, snr_db):  # each bisection step on stderr: a calibration takes minutes
        typer.echo(f"  {field} = {v:.4g}: median echo-cell SNR {snr_db:.2f} dB", err=True)

    if field == "timing_jitter_sigma_s":
        sigma, snr = calibrate_jitter_sigma_s(cfg, c.scene, target_snr_db, seeds, cpis, progress=step)
    else:
        sigma, snr = calibrate_mechanism(cfg, c.scene, field, target_snr_db, seeds, cpis, progress=step)
    reached = abs(snr - target_snr_db) <= 0.05
    typer.echo(f"{field}: {sigma:.4g}   # median echo-cell SNR {snr:.2f} dB (target {target_snr_db:g} dB"
               f"{'' if reached else ': NOT reached in the bracket ' + str(CALIBRATABLE[field])}) "
               f"over seeds {seeds}, {len(cpis)} CPI(s) each, {c.name}/{configuration}")


@calibrate_app.command("bearing")
def calibrate_bearing(
    manifest: Path = typer.Argument(..., help="Campaign manifest holding the configuration to calibrate."),
    allow_outside: bool = ALLOW_OUTSIDE,
    configuration: str = typer.Option(..., "--config", "-c", help="The configuration (its other impairments held)."),
    target_corr: float = typer.Option(-0.24, "--target-corr", help="Correlation of |azimuth error| with the "
                                      "bistatic angle to reach (the paper's flat-LOS value, Fig. err_angle)."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Seeds (default: all the manifest's)."),
    field: str = typer.Option("echo_diffuse_fraction", "--field", help="The mechanism parameter to bisect "
                              "(echo_diffuse_fraction: cand_speckle_cpi's)."),
):
    """Bisect one mechanism parameter onto the azimuth-error correlation with the bistatic angle."""
    from .families.testbed.calibration import BEARING_CALIBRATABLE, BEARING_TOL, calibrate_bearing_correlation

    _check_cfar_backend()
    c = _load(manifest, allow_outside)
    if configuration not in c.configs:
        _fail(f"error: --config: got {configuration!r}; expected one of {sorted(c.configs)}")
    if field not in BEARING_CALIBRATABLE:
        _fail(f"error: --field: got {field!r}; expected one of {sorted(BEARING_CALIBRATABLE)}")
    if not -1.0 <= target_corr <= 1.0:
        _fail(f"error: --target-corr: got {target_corr:g}; expected a correlation in [-1, 1]")
    seeds = list(seed or c.header.seeds)

    def step(v, r):  # each bisection step on stderr
        typer.echo(f"  {field} = {v:.4g}: |azimuth error| vs beta correlation {r:.3f}", err=True)

    value, corr = calibrate_bearing_correlation(c.configs[configuration], c.scene, field, target_corr, seeds,
                                                progress=step)
    reached = abs(corr - target_corr) <= BEARING_TOL
    typer.echo(f"{field}: {value:.4g}   # pooled |azimuth error| vs beta correlation {corr:.3f} (target "
               f"{target_corr:g}{'' if reached else ': NOT reached in the bracket ' + str(BEARING_CALIBRATABLE[field])}) "
               f"over seeds {seeds}, {c.name}/{configuration}")


@calibrate_app.command("cfar")
def calibrate_cfar(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding runs/."),
                   profile: str = typer.Option("ideal", "--profile", help="Whose learning seeds: ideal (the "
                                               "configurations) or a profile_twins profile (its twins, e.g. "
                                               "testbed: write the offset in twin_overrides).")):
    """The CFAR offset learned on detector_pfa's pooled learning seeds, and the detector campaigns' pooled results."""
    from .campaign.store import IntegrityError
    from .config.scenario import impairment_profiles
    from .families.detector.figures import learned_offset, summary

    if profile not in impairment_profiles():
        _fail(f"error: --profile: got {profile!r}; expected one of {', '.join(impairment_profiles())}")
    try:
        m = learned_offset(out, profile)
        if "learned_offset_db" not in m:
            _fail(f"error: {out / 'runs' / 'detector_pfa'}: no pooled learning result under profile {profile} "
                  "(run `isac run campaigns/detector_pfa.yaml` first; it needs sensing.cfar.calibration_seeds"
                  + ("" if profile == "ideal" else f" and profile_twins: [{profile}]") + ")")
        where = "manifest" if profile == "ideal" else f"twin_overrides.{profile}"
        typer.echo(f"offset_db: {m['learned_offset_db']:.3f}   # threshold {m['learned_threshold_db']:.2f} dB; "
                   f"{where} has {m['manifest_offset_db']:.3f} "
                   f"({'matches' if m['offset_matches_manifest'] else 'differs'})")
        if profile == "ideal":
            typer.echo(summary(out))
    except IntegrityError as exc:
        _fail(f"error: {exc}")


def main():  # console-script entry point
    from .process import no_pydantic_plugins_by_default, one_blas_thread_by_default, tune_gc

    one_blas_thread_by_default()  # before any command imports numpy
    no_pydantic_plugins_by_default()  # before the first model is built
    tune_gc()
    app()


if __name__ == "__main__":
    main()
