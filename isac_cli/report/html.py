"""``isac report``: one offline page of everything the earlier commands wrote.

``out/report/index.html`` (and the same tables in ``out/report/report.md``) shows the claims
and ideal-vs-testbed tables of ``isac claims``, every macro of the numbers files rendered under
the ideal and the testbed profile side by side (optionally against a reference set, e.g. the
paper's, with the :func:`~isac_cli.report.compare.compare` verdict), every figure, and, per
macro, where its value came from: the macro family, the configuration that family read under
each profile, and that configuration's seed directories (one page per campaign,
``out/report/campaigns/<campaign>.html``, linking each seed's ``run.yaml`` and tables).

It reads only stored results (``metrics/`` checked by :func:`~.aggregate.read_metrics`, the
claims tables, ``figures/``, ``runs/``); it never runs a simulation, and renders the numbers
into temporary folders, never into ``out/tex``. The pages are a pure function of those inputs:
no timestamp, sorted orders, the sha256 of the metrics instead of a date.
"""

from __future__ import annotations

import html
import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import pandas as pd

from ..campaign.store import bytes_hash, write_bytes
from ..plugins import MACRO_FAMILIES, POOLED_CONFIGURATION
from . import render as _render
from .aggregate import read_metrics, summarise
from .compare import Row, Value, compare, read_numbers, summary
from .macros import configuration_profile
from ..campaign import store

PROFILES = ("ideal", "testbed")
REPORT_DIR = "report"
CAMPAIGN_DIR = "campaigns"  # per-campaign run pages, below REPORT_DIR

# TeX in macro values shown as text (the tex value itself stays in the page's data-tex attribute)
TEX_DISPLAY = ((r"\textbf{??}", "??"), (r"$\pm$", "±"), ("$<$", "<"))

CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 90em; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.8em; border-bottom: 1px solid #ccc; } h3 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; } tr:target { background: #fff6c8; } section:target { background: #fffbe6; }
td.value { font-family: ui-monospace, monospace; white-space: nowrap; }
.missing { color: #999; } .note { color: #666; font-size: 0.9em; } .reads { color: #777; font-size: 0.85em; }
.within, .holds, .text-match { color: #176b2c; font-weight: 600; }
.outside, .does-not-hold, .text-differs { color: #a31515; font-weight: 600; }
.not-run { color: #999; }
code, .hash { font-family: ui-monospace, monospace; font-size: 0.9em; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figure img { max-width: 42em; width: 100%; border: 1px solid #ddd; }
nav a { margin-right: 1em; }
pre { background: #f7f7f7; padding: 0.5em; overflow-x: auto; font-size: 0.85em; }
"""


class ReportError(ValueError):
    """An argument the report cannot be built from (one-line message)."""


@dataclass(frozen=True)
class RunGroup:
    """The runs of one (campaign, configuration) the metrics hold, and its impairment profile."""

    campaign: str
    configuration: str
    profile: str
    seeds: tuple[int, ...]


@dataclass
class Rendering:
    """The numbers files rendered under one impairment profile."""

    profile: str
    numbers: dict[str, tuple[str, Value]]  # macro -> (numbers file, value)
    provenance: dict[str, tuple]  # macro -> tuple of render.Source
    used: dict[str, tuple[str | None, str]]  # macro family -> (configuration read, its profile)
    tables: dict[str, str]  # numbers files defining no macro (tabulars): name -> text


# -- inputs ----------------------------------------------------------------------------------------

def _profile_of(cfg: dict) -> str:
    """A resolved configuration's impairment profile."""
    return configuration_profile(cfg)


def render_profiles(tidy: pd.DataFrame, configs: dict, templates) -> dict[str, Rendering]:
    """Render every template under each of :data:`PROFILES` into a temporary folder and read it back."""
    out = {}
    for profile in PROFILES:
        used, prov = {}, {}
        with tempfile.TemporaryDirectory(prefix=f"isac-report-{profile}-") as tmp:
            written, _ = _render.render_all(tidy, templates, Path(tmp), configs, profile=profile, used=used,
                                            provenance=prov)
            numbers = read_numbers(Path(tmp))
            files_with_macros = {f for f, _ in numbers.values()}
            tables = {w.name: w.read_text(encoding="utf-8") for w in sorted(written)
                      if w.name not in files_with_macros}
        out[profile] = Rendering(profile, numbers, prov, used, tables)
    return out


def run_groups(tidy: pd.DataFrame, configs: dict) -> dict[tuple[str, str], RunGroup]:
    """(campaign, configuration) -> :class:`RunGroup` of every run in the metrics (pooled rows:
    a group with no seeds)."""
    keys = tidy[["campaign", "configuration", "seed"]].drop_duplicates()
    groups = {}
    for (camp, conf), g in keys.groupby(["campaign", "configuration"], sort=True):
        cfg = configs.get(camp, {}).get(conf)
        seeds = () if conf == POOLED_CONFIGURATION else tuple(sorted(int(s) for s in g.seed))
        groups[(str(camp), str(conf))] = RunGroup(str(camp), str(conf), _profile_of(cfg) if cfg else "-", seeds)
    return groups


def _read_table(path: Path) -> tuple[pd.DataFrame | None, str]:
    """A CSV of ``isac claims`` as strings, or None and why not (shown in the report)."""
    if not path.exists():
        return None, f"{path.name} not found: run `isac claims`"
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False), ""
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        return None, f"{path.name} unreadable ({type(exc).__name__}): rerun `isac claims`"


def _family_doc(name: str) -> str:
    try:
        return MACRO_FAMILIES.get(name).doc
    except KeyError:  # a family made up by a template or a claim
        return ""


# -- formatting --------------------------------------------------------------------------------------

def _e(x) -> str:
    return html.escape(str(x), quote=True)


def show_value(tex: str) -> str:
    """A macro value as page text: ``$\\pm$`` as ``±``, ``\\textbf{??}`` as ``??``."""
    for a, b in TEX_DISPLAY:
        tex = tex.replace(a, b)
    return tex


def _url(*parts: str) -> str:
    """A relative URL from path parts (``..`` kept, everything else percent-encoded)."""
    return "/".join(p if p == ".." else quote(p, safe="") for p in parts)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def _md(x) -> str:
    """Text in a Markdown table cell: Markdown's punctuation escaped, so TeX shows as written."""
    return re.sub(r"([\\`*_\[\]<>|#])", r"\\\1", str(x)).replace("\n", " ")


def _code(x) -> str:
    """A name (file, macro family, campaign/configuration) as a Markdown code span."""
    x = str(x)
    return f"`{x}`" if "`" not in x and "|" not in x else _md(x)


def _num(x: float) -> str:
    return "" if x is None or not math.isfinite(float(x)) else f"{float(x):.4g}"


def _verdict_class(v: str) -> str:
    return _slug(v.replace(" ", "-"))


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}</body>\n</html>\n")


def _html_table(head: list[str], rows: list[list[str]], cls: str = "") -> str:
    """A table of already-escaped cell HTML."""
    c = f' class="{cls}"' if cls else ""
    out = [f"<table{c}>", "<tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{x}</td>" for x in r) + "</tr>" for r in rows]
    return "\n".join(out) + "\n</table>\n"


def _md_table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


# -- the report --------------------------------------------------------------------------------------

class _Report:
    """Builds the pages from the loaded inputs (no I/O but reading the run directories' listings)."""

    def __init__(self, out: Path, tidy, configs, hashes, renders, groups, reference, rel_tol, ref_hashes,
                 templates_hashes, extra_hashes):
        self.out, self.tidy, self.configs, self.hashes, self.extra_hashes = out, tidy, configs, hashes, extra_hashes
        self.renders, self.groups, self.rel_tol = renders, groups, rel_tol
        self.reference, self.ref_hashes, self.templates_hashes = reference, ref_hashes, templates_hashes
        self.campaigns = sorted({c for c, _ in groups})
        self.pages = {c: f"{_slug(c)}.html" for c in self.campaigns}
        # macro order: by numbers file, then as the file defines them (ideal first, then testbed-only)
        order: dict[str, str] = {}
        for p in PROFILES:
            for name, (fname, _) in renders[p].numbers.items():
                order.setdefault(name, fname)
        self.files = sorted(set(order.values()) | {t for r in renders.values() for t in r.tables})
        self.macros = {f: [m for m, ff in order.items() if ff == f] for f in self.files}
        self.verdicts: dict[str, dict[str, Row]] = {}
        if reference is not None:
            for p in PROFILES:
                self.verdicts[p] = {r.macro: r for r in compare(reference, renders[p].numbers, rel_tol)}
        self.families = sorted({n for r in renders.values() for n in r.used}
                               | {s.family for r in renders.values() for v in r.provenance.values() for s in v})

    # runs on disk --------------------------------------------------------------------------------
    def run_files(self, g: RunGroup, seed: int) -> list[str]:
        d = store.run_dir(self.out, g.campaign, g.configuration, seed)
        names = sorted(p.name for p in d.glob("*.parquet")) if d.is_dir() else []
        return (["run.yaml"] if (d / "run.yaml").is_file() else []) + names

    def pooled_files(self, campaign: str) -> list[Path]:
        """Files of a campaign's pooled (campaign-level) nodes on disk, if the store keeps any
        (``runs/<campaign>/_pooled/<family>/...``), relative to ``runs/<campaign>/_pooled``."""
        d = store.runs_root(self.out) / campaign / store.POOLED_DIR
        if not d.is_dir():
            return []
        # lock files and other dot files are the store's, not results
        return sorted(p.relative_to(d) for p in d.rglob("*") if p.is_file() and not p.name.startswith("."))

    def unaggregated(self) -> list[str]:
        """Run directories on disk the metrics do not hold (run after the last `isac aggregate`)."""
        have = {(g.campaign, g.configuration, s) for g in self.groups.values() for s in g.seeds}
        found = []
        for d in store.all_run_dirs(self.out):
            camp, conf, seed = d.parts[-3], d.parts[-2], d.parts[-1][len("seed-"):]
            if not seed.isdigit() or (camp, conf, int(seed)) not in have:
                found.append(f"{camp}/{conf}/{d.name}")
        return found

    # a source's target ---------------------------------------------------------------------------
    def source_target(self, src) -> tuple[str | None, str]:
        """(href from index.html or None when no run holds it, label) of a Source's configuration."""
        if src.configuration is None:
            ok = src.campaign in self.pages
            return (_url(CAMPAIGN_DIR, self.pages[src.campaign]) if ok else None,
                    f"{src.campaign} (all configurations)")
        label = f"{src.campaign}/{src.configuration}"
        if (src.campaign, src.configuration) not in self.groups:
            return None, label
        return _url(CAMPAIGN_DIR, self.pages[src.campaign]) + "#" + _slug(f"conf-{src.configuration}"), label

    @staticmethod
    def no_runs(src) -> str:
        """Why a source has no link: the metrics hold no run (or pooled row) of it."""
        return "no pooled rows in the metrics" if src.configuration == POOLED_CONFIGURATION else "no runs"

    def source_html(self, src, profile: str) -> str:
        href, label = self.source_target(src)
        fam = f'<a href="#{_e(_slug("family-" + src.family))}">{_e(src.family)}</a>'
        conf = f'<a href="{_e(href)}">{_e(label)}</a>' if href else \
            f'<span class="missing">{_e(label)}: {self.no_runs(src)}</span>'
        note = ""
        if src.profile not in (profile, "-"):
            note = f' <span class="note">({_e(src.profile)}: no {_e(profile)} twin)</span>'
        via = {"preamble": " (value computed in the template preamble: every read there)",
               "previous": " (value computed since the previous macro)"}.get(src.via, "")
        reads = f'<br><span class="reads">{_e(", ".join(src.reads) + via)}</span>' if src.reads else ""
        return f"{fam} → {conf}{note}{reads}"

    def source_md(self, src, profile: str) -> str:
        _, label = self.source_target(src)
        if src.configuration is None:
            conf = _code(label)
        elif (src.campaign, src.configuration) not in self.groups:
            conf = f"{_code(label)} ({self.no_runs(src)})"
        else:
            conf = f"[{_code(label)}]({_url('..', 'runs', src.campaign, src.configuration)}/)"
        note = f" ({_md(src.profile)}: no {profile} twin)" if src.profile not in (profile, "-") else ""
        return f"{_code(src.family)} → {conf}{note}"

    # sections ------------------------------------------------------------------------------------
    def header(self) -> tuple[str, str]:
        n_runs = sum(len(g.seeds) for g in self.groups.values())
        n_conf = sum(1 for g in self.groups.values() if g.seeds)
        counts = ", ".join(f"{p}: {sum(not v.missing for _, v in self.renders[p].numbers.values())} of "
                           f"{len(self.renders[p].numbers)} macros determined" for p in PROFILES)
        inputs = [("metrics/metrics.parquet", self.hashes.get("metrics.parquet", "")),
                  ("metrics/configs.yaml", self.hashes.get("configs.yaml", ""))]
        inputs += [(f"metrics/{n}", h) for n, h in self.extra_hashes]
        inputs += [(f"templates/{n}", h) for n, h in sorted(self.templates_hashes.items())]
        inputs += [(f"reference/{n}", h) for n, h in sorted(self.ref_hashes.items())]
        lead = (f"{n_runs} run(s) of {n_conf} configuration(s) in {len(self.campaigns)} campaign(s); {counts}.")
        h = ["<h1>ISAC reproduction: results report</h1>",
             "<p class=\"note\">Generated by <code>isac report</code> from the stored results only (no simulation "
             "is run); no date on purpose: the page is a function of the files below (sha256).</p>",
             f"<p>{_e(lead)}</p>"]
        unagg = self.unaggregated()
        if unagg:
            h.append(f"<p class=\"missing\">{len(unagg)} run(s) on disk are not in the metrics (rerun "
                     f"<code>isac aggregate</code>): {_e(', '.join(unagg))}</p>")
        h.append("<details><summary>inputs (sha256)</summary>\n"
                 + _html_table(["file", "sha256"], [[_e(n), f'<span class="hash">{_e(v)}</span>'] for n, v in inputs])
                 + "</details>")
        nav = ["claims", "profiles", "signatures", "numbers", "families", "figures", "runs"]
        h.append("<nav>" + "".join(f'<a href="#{n}">{n}</a>' for n in nav) + "</nav>")
        md = ["# ISAC reproduction: results report", "",
              "Generated by `isac report` from the stored results only; no date: the report is a function of "
              "these inputs (sha256):", ""]
        md += [f"- `{n}`: `{v}`" for n, v in inputs]
        md += ["", _md(lead), ""]
        if unagg:
            md += [f"{len(unagg)} run(s) on disk are not in the metrics (rerun `isac aggregate`): "
                   + _md(", ".join(unagg)), ""]
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def claims(self, claims_csv, claims_note, profiles_csv, profiles_note) -> tuple[str, str]:
        from .claims import claims_markdown, table_markdown

        h, md = ['<h2 id="claims">Claims</h2>'], ["## Claims", ""]
        if claims_csv is None:
            h.append(f'<p class="missing">{_e(claims_note)}</p>')
            md += [_md(claims_note), ""]
        else:
            profs = list(dict.fromkeys(claims_csv.profile))
            rows = []
            for key, g in claims_csv.groupby("key", sort=False):
                r0, cells = g.iloc[0], []
                for p in profs:
                    r = g[g.profile == p]
                    if r.empty:
                        cells.append("")
                        continue
                    r = r.iloc[0]
                    cells.append(f'<span class="{_verdict_class(r.verdict)}">{_e(r.verdict)}</span>'
                                 + (f": {_e(r.measured)}" if r.measured else "")
                                 + (f'<br><span class="reads">reads {_e(r.configurations)}</span>'
                                    if r.configurations else ""))
                rows.append([_e(r0.claim), _e(r0.test), *cells])
            h.append(_html_table(["claim", "test", *map(_e, profs)], rows))
            md += [claims_markdown(claims_csv), ""]
        h.append('<h2 id="profiles">Ideal vs testbed</h2>')
        md += ["## Ideal vs testbed", ""]
        if profiles_csv is None:
            h.append(f'<p class="missing">{_e(profiles_note)}</p>')
            md += [_md(profiles_note), ""]
        else:
            cols = list(profiles_csv.columns)
            h.append(_html_table([_e(c) for c in cols], [[_e(r[c]) for c in cols] for _, r in profiles_csv.iterrows()]))
            md += [table_markdown(profiles_csv), ""]
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def signatures(self, sig_csv, sig_note, fal_csv) -> tuple[str, str]:
        """The text's statements about the testbed (``isac signatures``) and, when ``make
        mechanisms`` ran, the falsification table of the candidate mechanisms."""
        from .signatures import falsification_rows

        h, md = ['<h2 id="signatures">Signatures</h2>'], ["## Signatures", ""]
        if sig_csv is None:
            note = sig_note.replace("isac claims", "isac signatures")
            h.append(f'<p class="missing">{_e(note)}</p>')
            md += [_md(note), ""]
        else:
            cols = ["id", "profile", "verdict", "measured", "expected", "source", "quote"]
            rows = [[_e(r[c]) if c != "verdict" else f'<span class="{_verdict_class(r[c])}">{_e(r[c])}</span>'
                     for c in cols] for _, r in sig_csv.iterrows()]
            h.append(_html_table(cols, rows))
            md += [_md_table(cols, [[_md(r[c]) for c in cols] for _, r in sig_csv.iterrows()]), ""]
        h.append('<h3 id="falsification">Candidate mechanisms (falsification)</h3>')
        md += ["### Candidate mechanisms (falsification)", ""]
        if fal_csv is None:
            note = "no falsification table: run `make mechanisms` (isac signatures --candidates)"
            h.append(f'<p class="missing">{_e(note)}</p>')
            md += [_md(note), ""]
        else:
            head, rows = falsification_rows(fal_csv)
            h.append(_html_table([_e(x) for x in head], [[_e(c.replace("**", "")) for c in r] for r in rows]))
            md += [_md_table(head, rows), ""]
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def verdict_cells(self, m: str) -> tuple[list[str], list[str]]:
        """The reference value and each profile's verdict of macro ``m`` (HTML cells, Markdown cells)."""
        rv = self.reference.get(m)
        ch = [f'<td class="value reference">{_e(show_value(rv[1].text)) if rv else ""}</td>']
        cm = [_md(show_value(rv[1].text)) if rv else ""]
        for p in PROFILES:
            r = self.verdicts[p].get(m)
            if r is None:  # a macro of ours the reference does not have
                ch.append('<td class="verdict"></td>')
                cm.append("")
                continue
            numeric = r.verdict in ("within", "outside")
            detail = f" (Δ {_num(r.difference)}, tol {_num(r.tolerance)})" if numeric else ""
            ch.append(f'<td class="verdict" data-profile="{p}"><span class="{_verdict_class(r.verdict)}">'
                      f"{_e(r.verdict)}</span>{_e(detail)}</td>")
            cm.append(_md(r.verdict + detail))
        return ch, cm

    def macro_row(self, m: str, fname: str) -> tuple[str, list[str]]:
        """One macro: its value under each profile, the reference columns, and where each value came from."""
        ch, cm = [], []
        for p in PROFILES:
            v = self.renders[p].numbers.get(m, (fname, Value("")))[1]
            cls = "value missing" if v.missing else "value"
            ch.append(f'<td class="{cls}" data-profile="{p}" data-tex="{_e(v.text)}">{_e(show_value(v.text))}</td>')
            cm.append(_md(show_value(v.text)))
        if self.reference is not None:
            h, md = self.verdict_cells(m)
            ch, cm = ch + h, cm + md
        for p in PROFILES:
            srcs = self.renders[p].provenance.get(m, ())
            inner = "<br>".join(self.source_html(s, p) for s in srcs) or '<span class="note">no metric read</span>'
            ch.append(f'<td class="from" data-profile="{p}">{inner}</td>')
            cm.append("; ".join(self.source_md(s, p) for s in srcs))
        row = f'<tr id="{_e(_slug("macro-" + m))}"><td><code>\\{_e(m)}</code></td>' + "".join(ch) + "</tr>"
        return row, [f"`\\{m}`", *cm]

    def numbers(self) -> tuple[str, str]:
        ref = self.reference is not None
        h = ['<h2 id="numbers">Numbers</h2>',
             "<p class=\"note\">Every macro of the numbers files, rendered from the metrics under each impairment "
             "profile (a family reads its configuration's twin under the profile where the campaign runs one). "
             "“from”: the macro family, the configuration it read (its runs) and what it read there.</p>"]
        md = ["## Numbers", ""]
        if ref:
            counts = "; ".join(f"{p}: " + ", ".join(f"{n} {k}" for k, n in summary(list(v.values())).items())
                               for p, v in self.verdicts.items())
            line = (f"Reference: {len(self.reference)} macro(s), tolerance max(2 sd, {self.rel_tol:g} × |reference|). "
                    + counts)
            h.append(f'<p id="reference-summary">{_e(line)}</p>')
            md += [_md(line), ""]
        h.append("<p>" + " ".join(f'<a href="#{_e(_slug("file-" + f))}">{_e(f)}</a>' for f in self.files) + "</p>")
        head = ["macro", *PROFILES] + (["reference", *(f"verdict ({p})" for p in PROFILES)] if ref else []) \
            + [f"from ({p})" for p in PROFILES]
        for f in self.files:
            h.append(f'<h3 id="{_e(_slug("file-" + f))}">{_e(f)}</h3>')
            md += [f"### {_code(f)}", ""]
            if not self.macros[f]:  # a tabular: shown as rendered
                for p in PROFILES:
                    text = self.renders[p].tables.get(f, "")
                    h.append(f"<p>{_e(p)}:</p>\n<pre>{_e(text)}</pre>")
                    md += [f"{p}:", "", "```tex", text.rstrip("\n"), "```", ""]
                continue
            rows = [self.macro_row(m, f) for m in self.macros[f]]
            h.append("<table>\n<tr>" + "".join(f"<th>{_e(x)}</th>" for x in head) + "</tr>\n"
                     + "\n".join(r for r, _ in rows) + "\n</table>")
            md += [_md_table(head, [r for _, r in rows])]
        if ref:
            ours = set().union(*(r.numbers for r in self.renders.values()))
            extra = [m for m in self.reference if m not in ours]
            if extra:
                title = "Reference macros this reproduction does not define"
                h.append(f'<h3 id="reference-only">{title}</h3>')
                h.append(_html_table(["macro", "file", "reference"],
                                     [[f"<code>\\{_e(m)}</code>", _e(self.reference[m][0]),
                                       _e(show_value(self.reference[m][1].text))] for m in extra]))
                md += [f"### {title}", "",
                       _md_table(["macro", "file", "reference"],
                                 [[f"`\\{m}`", _code(self.reference[m][0]), _md(show_value(self.reference[m][1].text))]
                                  for m in extra])]
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def family_rows(self):
        for name in self.families:
            n = sum(1 for r in self.renders.values() for v in r.provenance.values() if any(s.family == name for s in v))
            yield name, _family_doc(name), n

    def families_section(self) -> tuple[str, str]:
        h = ['<h2 id="families">Macro families</h2>',
             '<p class="note">Which configuration each macro family reads under each profile.</p>']
        md = ["## Macro families", ""]
        rows_h, rows_m = [], []
        for name, doc, n in self.family_rows():
            ch, cm = [], []
            for p in PROFILES:
                conf, prof = self.renders[p].used.get(name, (None, "-"))
                # the family's configuration under p is the same in every macro it fed: take the first
                src = next((s for v in self.renders[p].provenance.values() for s in v if s.family == name), None)
                if src is None:  # selected by a template but never read
                    ch.append(f"{_e(conf)} ({_e(prof)})" if conf else "")
                    cm.append(_md(f"{conf} ({prof})") if conf else "")
                    continue
                href, label = self.source_target(src)
                text = f"{label} ({prof})"
                ch.append(f'<a href="{_e(href)}">{_e(text)}</a>' if href else
                          f'<span class="missing">{_e(text)}: {self.no_runs(src)}</span>')
                cm.append(f"{_code(label)} ({_md(prof)})" + ("" if href else f": {self.no_runs(src)}"))
            rows_h.append(f'<tr id="{_e(_slug("family-" + name))}"><td>{_e(name)}</td><td>{_e(doc)}</td>'
                          + "".join(f"<td>{c}</td>" for c in ch) + f"<td>{n}</td></tr>")
            rows_m.append([_code(name), _md(doc), *cm, str(n)])
        head = ["family", "about", *(f"reads ({p})" for p in PROFILES), "macros"]
        h.append("<table>\n<tr>" + "".join(f"<th>{_e(x)}</th>" for x in head) + "</tr>\n" + "\n".join(rows_h)
                 + "\n</table>")
        md.append(_md_table(head, rows_m))
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def figures(self) -> tuple[str, str]:
        d = self.out / "figures"
        pngs = sorted(d.glob("*.png")) if d.is_dir() else []
        pdfs = {p.stem: p for p in sorted(d.glob("*.pdf"))} if d.is_dir() else {}
        h, md = ['<h2 id="figures">Figures</h2>'], ["## Figures", ""]
        if not pngs and not pdfs:
            h.append('<p class="missing">no figures: run <code>isac figures</code></p>')
            md += ["no figures: run `isac figures`", ""]
            return "\n".join(h) + "\n", "\n".join(md) + "\n"
        for p in pngs:
            pdf = pdfs.get(p.stem)
            link = f' (<a href="{_e(_url("..", "figures", pdf.name))}">PDF</a>)' if pdf else ""
            h.append(f'<figure id="{_e(_slug("figure-" + p.stem))}"><img src="{_e(_url("..", "figures", p.name))}" '
                     f'alt="{_e(p.stem)}"><figcaption>{_e(p.stem)}{link}</figcaption></figure>')
            md += [f"![{_md(p.stem)}]({_url('..', 'figures', p.name)})", "",
                   f"{_code(p.stem)}" + (f" ([PDF]({_url('..', 'figures', pdf.name)}))" if pdf else ""), ""]
        only_pdf = [s for s in pdfs if not (d / f"{s}.png").exists()]
        if only_pdf:
            h.append("<p>PDF only: " + ", ".join(f'<a href="{_e(_url("..", "figures", pdfs[s].name))}">{_e(s)}</a>'
                                                  for s in only_pdf) + "</p>")
            md += ["PDF only: " + ", ".join(f"[{_md(s)}]({_url('..', 'figures', pdfs[s].name)})" for s in only_pdf), ""]
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    def runs_section(self) -> tuple[str, str]:
        h = ['<h2 id="runs">Runs</h2>', '<p class="note">Every configuration in the metrics; its page lists the seed '
             "directories (run record and tables) and the metrics over its seeds.</p>"]
        md = ["## Runs", ""]
        rows_h, rows_m = [], []
        for (camp, conf), g in sorted(self.groups.items()):
            href = _url(CAMPAIGN_DIR, self.pages[camp]) + "#" + _slug(f"conf-{conf}")
            seeds = " ".join(str(s) for s in g.seeds) if g.seeds else "pooled over the campaign's runs"
            rows_h.append([_e(camp), f'<a href="{_e(href)}">{_e(conf)}</a>', _e(g.profile), _e(seeds)])
            md_seeds = ", ".join(f"[{s}]({_url('..', store.RUNS, camp, conf, store.seed_name(s), 'run.yaml')})"
                                 for s in g.seeds if "run.yaml" in self.run_files(g, s)) or _md(seeds)
            rows_m.append([_code(camp), _code(conf), _md(g.profile), md_seeds])
        h.append(_html_table(["campaign", "configuration", "profile", "seeds"], rows_h))
        md.append(_md_table(["campaign", "configuration", "profile", "seeds (run.yaml)"], rows_m))
        return "\n".join(h) + "\n", "\n".join(md) + "\n"

    # per-campaign pages --------------------------------------------------------------------------
    def campaign_page(self, camp: str, stats: pd.DataFrame) -> str:
        back = "../index.html"
        body = [f'<p><a href="{back}">← report</a></p>', f"<h1>Campaign {_e(camp)}</h1>"]
        readers: dict[str, list[tuple[str, str]]] = {}  # configuration -> (profile, macro) reading it
        for p in PROFILES:
            for m, srcs in self.renders[p].provenance.items():
                for s in srcs:
                    if s.campaign == camp:
                        readers.setdefault(s.configuration or "", []).append((p, m))
        confs = sorted(conf for (c, conf) in self.groups if c == camp)
        body.append("<p>" + " ".join(f'<a href="#{_e(_slug("conf-" + c))}">{_e(c)}</a>' for c in confs) + "</p>")
        if readers.get(""):
            body.append("<p>Macros pooled over every configuration: " + self._macro_links(readers[""], back) + "</p>")
        for conf in confs:
            g = self.groups[(camp, conf)]
            body.append(f'<section id="{_e(_slug("conf-" + conf))}">\n<h2>{_e(camp)} / {_e(conf)}</h2>')
            body.append(f"<p>impairment profile: {_e(g.profile)}</p>")
            if g.seeds:
                rows = []
                for s in g.seeds:
                    files = self.run_files(g, s)
                    links = [f'<a href="{_e(_url("..", "..", store.RUNS, camp, conf, store.seed_name(s), n))}">{_e(n)}</a>'
                             for n in files]
                    rows.append([_e(store.seed_name(s)), " ".join(links) or '<span class="missing">directory missing</span>'])
                body.append(_html_table(["seed directory", "files"], rows))
            else:
                body.append("<p>Campaign-level rows, pooled over the runs of the configurations of this campaign "
                            "that list the pooled family.</p>")
                files = self.pooled_files(camp)
                if files:
                    body.append("<p>" + " ".join(
                        f'<a href="{_e(_url("..", "..", store.RUNS, camp, store.POOLED_DIR, *f.parts))}">'
                        f"{_e(f.as_posix())}</a>" for f in files) + "</p>")
            if readers.get(conf):
                body.append("<p>Macros read from here: " + self._macro_links(readers[conf], back) + "</p>")
            st = stats[(stats.campaign == camp) & (stats.configuration == conf)]
            if len(st):
                st = st.sort_values(["family", "metric", "pair", "target"])
                # column values, not a Series per row (iterrows cost ~2 s over a make-all tree)
                rows = [[_e(f), _e(m), _e(p), _e(t), _e(_num(mu)), _e(_num(sd)), _e(int(n))]
                        for f, m, p, t, mu, sd, n in zip(*(st[c].to_numpy(object) for c in
                                                           ("family", "metric", "pair", "target", "mean", "std", "n")))]
                body.append(f"<details><summary>{len(rows)} metric(s) over its seeds</summary>\n"
                            + _html_table(["metric family", "metric", "pair", "target", "mean", "sd", "n"], rows)
                            + "</details>")
            body.append("</section>")
        return _page(f"ISAC report: campaign {camp}", "\n".join(body) + "\n")

    @staticmethod
    def _macro_links(pairs: list[tuple[str, str]], back: str) -> str:
        by_macro: dict[str, list[str]] = {}
        for p, m in pairs:
            by_macro.setdefault(m, []).append(p)
        return ", ".join(f'<a href="{_e(back)}#{_e(_slug("macro-" + m))}">{_e(m)}</a> ({_e("/".join(sorted(ps)))})'
                         for m, ps in sorted(by_macro.items()))


def write_report(out: Path, templates, reference: Path | None = None, rel_tol: float = 0.1) -> list[Path]:
    """Write ``out/report/index.html`` and ``out/report/report.md`` (+ one page per campaign,
    ``out/report/campaigns/<campaign>.html``) atomically; return the files written.

    Parameters
    ----------
    out : the output root (``metrics/``, ``runs/``, ``figures/`` below it), as the other commands.
    templates : the folder of ``*.tex.j2`` templates, or a list of folders (rendered under each
        profile into temporary folders, never into ``out/tex``).
    reference : a folder of reference numbers files (``*.tex``, e.g. the paper's), or None.
    rel_tol : relative tolerance of the reference comparison (:func:`~.compare.compare`:
        ``max(2 sd, rel_tol * |reference|)``).

    Raises
    ------
    IntegrityError : the metrics are missing or not what ``isac aggregate`` wrote
        (:func:`~.aggregate.read_metrics`).
    TemplateError : a template does not render.
    ReportError : ``templates`` / ``reference`` is not a folder, the reference holds no macro, or
        ``rel_tol`` is not a finite number >= 0.

    Everything is read and built before the first file is written; the campaign pages go first
    and ``index.html`` last, so the index never links a page not yet written. Pages of campaigns
    no longer in the metrics are removed.
    """
    out = Path(out)
    dirs = [Path(d) for d in (templates if isinstance(templates, (list, tuple)) else [templates])]
    if not (isinstance(rel_tol, (int, float)) and math.isfinite(rel_tol) and rel_tol >= 0):
        raise ReportError(f"--rel-tol: got {rel_tol!r}; expected a finite number >= 0")
    for d in dirs:
        if not d.is_dir():
            raise ReportError(f"{d}: template folder not found")
    ref, ref_hashes = None, {}
    if reference is not None:
        reference = Path(reference)
        if not reference.is_dir():
            raise ReportError(f"{reference}: not a folder of numbers files")
        ref = read_numbers(reference)
        if not ref:
            raise ReportError(f"{reference}: no \\newcommand macro in any *.tex file")
        ref_hashes = {f.name: bytes_hash(f.read_bytes()) for f in sorted(reference.glob("*.tex"))}
    tidy, configs, hashes = read_metrics(out / "metrics")
    renders = render_profiles(tidy, configs, dirs)
    groups = run_groups(tidy, configs)
    tpl_hashes = {f.name: bytes_hash(f.read_bytes()) for d in dirs for f in sorted(d.glob("*.tex.j2"))}
    mdir = out / "metrics"
    claims_csv, claims_note = _read_table(mdir / "claims.csv")
    profiles_csv, profiles_note = _read_table(mdir / "profiles.csv")
    sig_csv, sig_note = _read_table(mdir / "signatures.csv")
    fal_csv, _ = _read_table(mdir / "falsification.csv")
    extra = [(n, bytes_hash((mdir / n).read_bytes()))
             for n in ("claims.csv", "profiles.csv", "signatures.csv", "falsification.csv") if (mdir / n).exists()]
    rep = _Report(out, tidy, configs, hashes, renders, groups, ref, rel_tol, ref_hashes, tpl_hashes, extra)

    parts = [rep.header(), rep.claims(claims_csv, claims_note, profiles_csv, profiles_note),
             rep.signatures(sig_csv, sig_note, fal_csv), rep.numbers(),
             rep.families_section(), rep.figures(), rep.runs_section()]
    index = _page("ISAC reproduction: results report", "".join(h for h, _ in parts))
    md = "\n".join(m.rstrip("\n") + "\n" for _, m in parts)
    stats = summarise(tidy)
    pages = {c: rep.campaign_page(c, stats) for c in rep.campaigns}

    rdir = out / REPORT_DIR
    written = []
    for camp, text in pages.items():
        path = rdir / CAMPAIGN_DIR / rep.pages[camp]
        write_bytes(text.encode("utf-8"), path)
        written.append(path)
    for name, text in (("report.md", md), ("index.html", index)):
        write_bytes(text.encode("utf-8"), rdir / name)
        written.append(rdir / name)
    keep = {p.name for p in written}
    for stale in sorted((rdir / CAMPAIGN_DIR).glob("*.html")):  # campaigns no longer in the metrics
        if stale.name not in keep:
            stale.unlink()
    return written
