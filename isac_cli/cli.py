"""The ``isac`` command line: run campaigns, validate manifests, benchmark the sensing stage."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Optional

import typer

from .campaign.manifest import ManifestError, load_campaign

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="UL-SRS bistatic ISAC reproduction pipeline: channel -> gNB sensing -> xApp tracker.")

OUT_DEFAULT = Path("outputs")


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


def _load(manifest: Path):
    try:
        return load_campaign(manifest)
    except ManifestError as exc:
        _fail(f"error: {exc}")


@app.command()
def validate(
    manifests: list[Path] = typer.Argument(..., help="Campaign manifest YAML files."),
    show: bool = typer.Option(False, "--show", help="Print each resolved manifest (extends merged) as YAML; "
                                                    "the status lines become YAML comments."),
):
    """Check manifests; print an ok line and each run's cost estimate per file, exit 2 on the first bad one.

    Estimate per configuration: CPIs, pairs, range-Doppler map size, peak memory and time of one
    run on one core; then the campaign's total (before reuse of cached stages).
    """
    import yaml

    from .campaign.checks import estimate_cost, format_bytes, format_seconds, machine_memory_bytes

    for i, m in enumerate(manifests):
        c = _load(m)
        seeds = len(c.header.seeds)
        lines = [f"ok: {m}: campaign {c.name}, {len(c.configs)} configuration(s) x {seeds} seed(s)"]
        costs = {name: estimate_cost(cfg) for name, cfg in c.configs.items()}
        for name, cost in costs.items():
            lines.append(f"  estimate {name}: {cost.summary()}")
        total_s = sum(cost.seconds for cost in costs.values()) * seeds
        peak = max(cost.peak_bytes for cost in costs.values())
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


@app.command()
def run(
    manifests: list[Path] = typer.Argument(..., help="Campaign manifest YAML files."),
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root (runs/ and cache/ go below it)."),
    jobs: int = typer.Option(0, "--jobs", "-j", help="Worker processes; 0 = all cores."),
    force: bool = typer.Option(False, "--force", help="Recompute completed runs and cached stages."),
    configuration: Optional[list[str]] = typer.Option(None, "--config", "-c", help="Only these configurations."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Only these seeds."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", help="Run on Dask (extra `dask`): a scheduler address (tcp://host:8786; --out on a "
                                  "shared filesystem) or `local` (a LocalCluster of --jobs workers, default 2)."),
):
    """Expand configurations x seeds into runs and execute them (completed runs are skipped)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    _check_cfar_backend()
    from .campaign.executor import plan, run_jobs

    if scheduler is not None:
        try:
            from .campaign import dask_executor
        except ImportError:
            _fail("error: --scheduler needs the dask extra: pip install 'isac[dask]'")

    camps = [_load(m) for m in manifests]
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
    t0 = time.perf_counter()
    counts = {"done": 0, "skipped": 0}
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  transient=False, disable=not sys.stderr.isatty()) as prog:
        task = prog.add_task("runs", total=len(jobs_list))

        def on_done(job, status):
            counts[status] += 1
            prog.update(task, advance=1, description=f"{job.campaign}/{job.configuration}/seed-{job.seed}")

        try:
            if scheduler is None:
                run_jobs(jobs_list, jobs or os.cpu_count(), force, on_done)
            else:
                try:
                    client, cluster = dask_executor.connect(scheduler, jobs or 2)
                except (OSError, TimeoutError, ValueError) as exc:
                    why = (str(exc) or type(exc).__name__).splitlines()[0]
                    _fail(f"error: --scheduler {scheduler}: cannot connect ({why})")
                try:
                    dask_executor.run_jobs(jobs_list, scheduler, force, on_done, client=client)
                finally:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        except KeyboardInterrupt:
            # pending runs cancelled, workers stopped; artifacts are atomic and run.yaml comes last,
            # so an interrupted run is simply incomplete (the next `isac run` computes it)
            prog.stop()
            typer.echo(f"interrupted: {counts['done']} run(s) computed, {counts['skipped']} skipped; "
                       f"{len(jobs_list) - counts['done'] - counts['skipped']} left incomplete", err=True)
            raise typer.Exit(130)
    typer.echo(f"{counts['done']} run(s) computed, {counts['skipped']} skipped in "
               f"{time.perf_counter() - t0:.1f} s; artifacts under {out / 'runs'}")


@app.command()
def aggregate(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding runs/.")):
    """Compute every run's metrics into tidy tables: outputs/metrics/{metrics,summary}.{parquet,csv}."""
    from .campaign.store import IntegrityError
    from .report.aggregate import write_tables

    runs = out / "runs"
    if not runs.is_dir():
        _fail(f"error: {runs}: no runs found (run `isac run` first)")
    try:  # every artifact is checked against its run.yaml; the hashes read go to metrics/inputs.yaml
        t, s = write_tables(runs, out / "metrics")
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    n = t[["campaign", "configuration", "seed"]].drop_duplicates().shape[0] if len(t) else 0
    typer.echo(f"{n} run(s), {len(t)} metric rows -> {out / 'metrics'}")


@app.command("render-tex")
def render_tex(
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/."),
    templates: Path = typer.Option(Path("templates"), "--templates", help="Folder of *.tex.j2 templates."),
    allow_missing: bool = typer.Option(False, "--allow-missing", help="Exit 0 even if some macros are undetermined."),
    profile: str = typer.Option("testbed", "--profile", help="Impairment profile to render (ideal | testbed): each "
                                "macro family reads its configuration's twin under it where the campaign runs one."),
):
    """Fill the paper's numbers files (outputs/tex/) from the aggregated metrics."""
    from .campaign.store import IntegrityError
    from .report.aggregate import read_metrics
    from .report.render import render_all

    mfile = out / "metrics" / "metrics.parquet"
    if not mfile.exists():
        _fail(f"error: {mfile}: not found (run `isac aggregate` first)")
    if not templates.is_dir():
        _fail(f"error: {templates}: template folder not found")
    try:  # exactly what `isac aggregate` wrote (its metrics/inputs.yaml); the hashes go to tex/inputs.yaml
        tidy, configs, read = read_metrics(out / "metrics")
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    from .config.scenario import impairment_profiles

    if profile not in impairment_profiles():
        _fail(f"error: --profile: got {profile!r}; expected one of {impairment_profiles()}")
    from .report.render import TemplateError

    used: dict = {}
    try:
        written, missing = render_all(tidy, templates, out / "tex", configs, inputs=read, profile=profile, used=used)
    except TemplateError as exc:
        _fail(f"error: {exc}")
    for w in written:
        typer.echo(f"wrote {w}")
    other = sorted(f"{n} ({p})" for n, (_, p) in used.items() if p not in (profile, "-"))
    typer.echo(f"profile {profile}: {sum(p == profile for _, p in used.values())} macro family(ies)"
               + (f"; no {profile} configuration, rendered as run: {', '.join(other)}" if other else ""))
    if missing:
        typer.echo(f"{len(missing)} macro(s) not determined by any run: {' '.join(missing)}", err=True)
        if not allow_missing:
            raise typer.Exit(1)


@app.command()
def figures(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding runs/.")):
    """Draw the paper's figures (PDF and PNG) into outputs/figures/."""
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
def bench(repeat: int = typer.Option(20, help="Timed repetitions (min and median reported).")):
    """Time each sensing stage against the floor of its own transforms, and OS-CFAR against ndimage."""
    from .bench import sensing_bench

    _check_cfar_backend()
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
    """Compare outputs/tex/ with reference numbers files macro by macro (value, difference, within tolerance)."""
    from .report.compare import compare as cmp_rows, read_numbers, to_csv, to_markdown

    for d in (reference, out / "tex"):
        if not d.is_dir():
            _fail(f"error: {d}: not a folder of numbers files")
    if fmt not in ("markdown", "csv"):
        _fail(f"error: --format: got {fmt!r}; expected markdown or csv")
    rows = cmp_rows(read_numbers(reference), read_numbers(out / "tex"), rel_tol)
    typer.echo((to_csv if fmt == "csv" else to_markdown)(rows), nl=False)


@app.command()
def live(
    manifest: Path = typer.Argument(..., help="Campaign manifest YAML file."),
    configuration: Optional[list[str]] = typer.Option(None, "--config", "-c", help="Only these configurations."),
    seed: Optional[list[int]] = typer.Option(None, "--seed", "-s", help="Only these seeds."),
    out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root (runs/ goes below it, as for `isac run`)."),
    pace: str = typer.Option("radio", "--pace", help="radio (one CPI per T_CPI = 640 ms), max, or a period [s]."),
    transport: str = typer.Option("e2", "--transport", help="e2 (RIC INDICATIONs via the RIC), queue (direct "
                                                            "gNB -> xApp path) or both (tracker fed by E2)."),
    payload: str = typer.Option("plain", "--payload", help="E2SM-SENS payload: plain (SM-SENS report) or asn1."),
    store: str = typer.Option("sqlite", "--store", help="Track store: sqlite (run dir) or redis://HOST:PORT/DB."),
    dashboard: Optional[str] = typer.Option(None, "--dashboard", help="Also serve the dashboard at HOST:PORT "
                                                                      "(kept up after the run until Ctrl-C)."),
):
    """Run the live sensing plane: gNB, RIC relay and xApp processes on loopback sockets (extra `live`).

    Each selected (configuration, seed) runs in turn and lands where `isac run` puts it, with the
    same artifacts plus latency.parquet; a configuration named e2, queue or both must be run with
    that --transport.
    """
    _check_cfar_backend()
    try:
        from .live.supervisor import LiveError, check_options, parse_listen, run_live
        from .live import e2ap

        e2ap.spec()
    except ImportError as exc:
        _fail(f"error: isac live needs the live extra: pip install 'isac[live]' ({exc.name} missing)")
    try:
        check_options(transport, pace, payload, store)
        if dashboard:
            parse_listen(dashboard)
    except LiveError as exc:
        _fail(f"error: {exc}")
    c = _load(manifest)
    runs = [(conf, s) for conf, s in c.runs() if (not configuration or conf in configuration)
            and (not seed or s in seed)]
    if not runs:
        _fail("error: no runs selected (check --config / --seed)")
    if dashboard and len(runs) > 1:
        _fail(f"error: --dashboard shows one run; {len(runs)} selected (pick one with -c and -s)")
    from .live.proc import TRANSPORTS

    for conf, _ in runs:
        if conf in TRANSPORTS and conf != transport:
            _fail(f"error: configuration {conf!r} is named for a transport; run it with --transport {conf} "
                  f"(got --transport {transport})")
    for conf, s in runs:
        try:
            run_live(c, conf, s, out, transport=transport, pace=pace, payload=payload, store=store,
                     dashboard=dashboard, info=lambda m: typer.echo(m, err=True))
        except LiveError as exc:
            _fail(f"error: live: {exc}", 1)
        except KeyboardInterrupt:
            raise typer.Exit(130)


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
    run_id = None
    if store:
        import yaml

        rec = yaml.safe_load((run_dir / "run.yaml").read_text()) if (run_dir / "run.yaml").exists() else None
        if rec is None:
            _fail(f"error: {run_dir / 'run.yaml'}: needed to name the run in --store {store}")
        run_id = f"{rec['campaign']}/{rec['configuration']}/seed-{rec['seed']}"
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
def claims(out: Path = typer.Option(OUT_DEFAULT, "--out", help="Output root holding metrics/.")):
    """Test the paper's qualitative claims on the aggregated metrics under each impairment profile.

    Prints the claims table (claim, test, holds / does not hold / not run per profile) and the
    ideal-vs-testbed table; writes both to metrics/{claims,profiles}.{md,csv}.
    """
    from .campaign.store import IntegrityError, write_text
    from .report.aggregate import read_metrics
    from .report.claims import claims_markdown, evaluate, profile_table, table_markdown

    try:
        tidy, configs, _ = read_metrics(out / "metrics")
    except IntegrityError as exc:
        _fail(f"error: {exc}")
    ev, pt = evaluate(tidy, configs), profile_table(tidy, configs)
    md, pmd = claims_markdown(ev), table_markdown(pt)
    write_text(md, out / "metrics" / "claims.md")
    write_text(ev.to_csv(index=False), out / "metrics" / "claims.csv")
    write_text(pmd, out / "metrics" / "profiles.md")
    write_text(pt.to_csv(index=False), out / "metrics" / "profiles.csv")
    typer.echo(md)
    typer.echo(pmd, nl=False)
    counts = ev.groupby(["profile", "verdict"]).size()
    typer.echo("; ".join(f"{p}: " + ", ".join(f"{n} {v}" for v, n in counts[p].items()) for p in ev.profile.unique()))


def main():  # console-script entry point
    app()


if __name__ == "__main__":
    main()
