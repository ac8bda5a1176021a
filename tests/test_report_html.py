"""The results report (``isac_cli.report.html.write_report``) on a small real output tree.

The fixture runs the CLI (run, aggregate, claims, figures) on tests/data/smoke.yaml and a
two-configuration flat-LOS campaign (tests/data/report_flat.yaml: the ideal baseline and its
testbed twin), then writes the report. The browser test opens every page in Debian's headless
Chromium (Playwright, as tests/test_live_dashboard.py) and is skipped where it is not installed.
"""

import hashlib
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.store import IntegrityError
from isac_cli.cli import app
from isac_cli.report.aggregate import read_metrics
from isac_cli.report.compare import parse_value
from isac_cli.report.html import ReportError, write_report
from isac_cli.report.render import render_all

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
TEMPLATES = ROOT / "templates"
CHROMIUM = "/usr/bin/chromium"
PROFILES = ("ideal", "testbed")
VOID = {"img", "br", "meta", "link", "hr", "input"}


class Page(HTMLParser):
    """Every element of a page: tag, attributes, text and the ids of the elements around it."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.elements, self._open = [], []
        self.feed(text)
        self.close()
        assert not self._open, f"unclosed elements: {[e['tag'] for e in self._open]}"

    def handle_starttag(self, tag, attrs):
        el = {"tag": tag, "attrs": dict(attrs), "text": [], "within": [e["attrs"].get("id") for e in self._open]}
        self.elements.append(el)
        if tag not in VOID:
            self._open.append(el)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        assert self._open and self._open[-1]["tag"] == tag, f"</{tag}> closes {self._open[-1]['tag']}"
        self._open.pop()

    def handle_data(self, data):
        for el in self._open:
            el["text"].append(data)

    def find(self, tag=None, **attrs):
        return [e for e in self.elements if (tag is None or e["tag"] == tag)
                and all(e["attrs"].get(k.replace("_", "-")) == v for k, v in attrs.items())]

    def ids(self) -> set:
        return {e["attrs"]["id"] for e in self.elements if "id" in e["attrs"]}


def text(el) -> str:
    return "".join(el["text"])


def macros_of(folder: Path) -> dict[str, str]:
    """``{macro: value text}`` of every ``\\newcommand`` in the folder's ``*.tex``, by brace
    matching (independent of the line-based reader the report uses; several may share a line)."""
    out = {}
    for f in sorted(folder.glob("*.tex")):
        t = f.read_text()
        for m in re.finditer(r"\\newcommand\{\\([A-Za-z]+)\}\{", t):
            depth, i = 1, m.end()
            while depth:
                depth += {"{": 1, "}": -1}.get(t[i], 0) if t[i - 1] != "\\" else 0
                i += 1
            out[m.group(1)] = t[m.end():i - 1]
    return out


def shown(tex: str) -> str:
    """How the page prints a macro value (±, ??, <) -- written out here, not imported."""
    return tex.replace(r"\textbf{??}", "??").replace(r"$\pm$", "±").replace("$<$", "<")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    root = tmp_path_factory.mktemp("report") / "out"
    runner = CliRunner()
    for args in (["run", str(DATA / "smoke.yaml"), str(DATA / "report_flat.yaml"), "--out", str(root), "-j", "1"],
                 ["aggregate", "--out", str(root)], ["claims", "--out", str(root)], ["figures", "--out", str(root)]):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, (args, res.output)
    assert sorted((root / "figures").glob("*.png")), "the flat-LOS figures were not drawn"
    return root


@pytest.fixture(scope="module")
def report(out):
    files = write_report(out, TEMPLATES)
    return {p: p.read_bytes() for p in files}


@pytest.fixture(scope="module")
def rendered(out, tmp_path_factory):
    """What render_all itself writes for each profile, and its provenance."""
    tidy, configs, _ = read_metrics(out / "metrics")
    res = {}
    for p in PROFILES:
        d, prov = tmp_path_factory.mktemp(f"tex-{p}"), {}
        render_all(tidy, TEMPLATES, d, configs, profile=p, provenance=prov)
        res[p] = (macros_of(d), prov)
    return res


def _other_root(out: Path, dest: Path, metrics_files=None) -> Path:
    """A second output root sharing runs/ and figures/ (symlinks), with its own report/."""
    dest.mkdir()
    for d in ("runs", "figures"):
        (dest / d).symlink_to(out / d, target_is_directory=True)
    if metrics_files is None:
        (dest / "metrics").symlink_to(out / "metrics", target_is_directory=True)
    else:
        (dest / "metrics").mkdir()
        for f in metrics_files:
            shutil.copy(out / "metrics" / f, dest / "metrics" / f)
    return dest


def test_files_and_header(out, report):
    rdir = out / "report"
    assert set(report) == {rdir / "index.html", rdir / "report.md", rdir / "campaigns" / "flat_los.html",
                           rdir / "campaigns" / "smoke.html"}
    sha = hashlib.sha256((out / "metrics" / "metrics.parquet").read_bytes()).hexdigest()
    index, md = report[rdir / "index.html"].decode(), report[rdir / "report.md"].decode()
    assert sha in index and sha in md
    for data in report.values():  # nothing depends on where the tree is, nor on when it was built
        assert str(out) not in data.decode() and "/tmp" not in data.decode()
    page = Page(index)
    assert [text(e) for e in page.find("h2")][:2] == ["Claims", "Ideal vs testbed"]
    assert "detection" in index.lower() and "holds" in index  # claims.csv was read
    assert not page.find("script") and not page.find("link")  # no JavaScript, no external stylesheet


def test_values_match_render_all(out, report, rendered):
    page = Page((out / "report" / "index.html").read_text())
    names = set().union(*(rendered[p][0] for p in PROFILES))
    rows = {e["attrs"]["id"][len("macro-"):] for e in page.find("tr") if e["attrs"].get("id", "").startswith("macro-")}
    assert rows == names and len(names) > 100
    for p in PROFILES:
        cells = {e["within"][-1][len("macro-"):]: e for e in page.find("td", data_profile=p)
                 if "value" in e["attrs"]["class"].split()}
        for name, tex in rendered[p][0].items():
            assert cells[name]["attrs"]["data-tex"] == tex, (p, name)
            assert text(cells[name]) == shown(tex), (p, name)
    # several macros on one line (hybrid_numbers.tex) are rows of their own
    assert {"MheightD", "MheightSDD"} <= rows
    # the columns are the profiles' own: the testbed twin's timing bias shows in the range RMSE
    ideal, testbed = (parse_value(rendered[p][0]["CAMPflatRangeRmse"]) for p in PROFILES)
    assert ideal.numeric and testbed.numeric and testbed.mean > ideal.mean + 1.0


def from_cells(page: Page) -> dict[tuple[str, str], list[str]]:
    """(macro, profile) -> the links of its "from" cell, in order."""
    cells, current = {}, None
    for e in page.elements:
        if e["tag"] in ("td", "th"):
            current = None
            if e["attrs"].get("class") == "from":
                key = (e["within"][-1][len("macro-"):], e["attrs"]["data-profile"])
                assert key not in cells, key
                current = cells[key] = []
        elif e["tag"] == "a" and current is not None:
            current.append(e["attrs"]["href"])
    return cells


def test_macro_links_to_the_runs_that_produced_it(out, report, rendered):
    rdir = out / "report"
    page, pages, records = Page((rdir / "index.html").read_text()), {}, {}
    cells = from_cells(page)
    expect = {"ideal": "baseline", "testbed": "testbed"}  # flat_los baseline and its testbed twin
    checked = 0
    for p in PROFILES:
        for name, sources in rendered[p][1].items():
            links = cells[(name, p)]
            with_runs = [s for s in sources if s.configuration not in (None, "_pooled")  # seed runs only
                         and (out / "runs" / s.campaign / s.configuration).is_dir()]
            if not with_runs:
                continue
            for s in with_runs:
                fam = f"#family-{s.family}"
                assert fam in links and f"family-{s.family}" in page.ids()
                href = links[links.index(fam) + 1]
                target = urlparse(href)
                f = (rdir / unquote(target.path)).resolve()
                if f not in pages:
                    pages[f] = Page(f.read_text())
                anchor = target.fragment
                assert anchor in pages[f].ids(), href
                runs = [a["attrs"]["href"] for a in pages[f].find("a") if anchor in a["within"]
                        and a["attrs"]["href"].endswith("run.yaml")]
                assert runs, href
                for r in runs:
                    run_yaml = (f.parent / unquote(r)).resolve()
                    if run_yaml not in records:
                        records[run_yaml] = yaml.safe_load(run_yaml.read_text())
                    rec = records[run_yaml]
                    assert (rec["campaign"], rec["configuration"]) == (s.campaign, s.configuration)
                    checked += 1
        # the flat-LOS range RMSE, known independently of the provenance code
        links = cells[("CAMPflatRangeRmse", p)]
        assert links[:2] == ["#family-CAMPflat", f"campaigns/flat_los.html#conf-{expect[p]}"]
        rec = yaml.safe_load((out / "runs" / "flat_los" / expect[p] / "seed-1001" / "run.yaml").read_text())
        assert (rec["config"].get("impairments") or {}).get("profile", "ideal") == p
    assert checked > 50


def _links(path: Path):
    page = Page(path.read_text())
    return page, [e["attrs"]["src"] for e in page.find("img")], [e["attrs"]["href"] for e in page.find("a")]


def test_every_link_and_image_resolves(out, report):
    html_files = [p for p in report if p.suffix == ".html"]
    ids = {p.resolve(): Page(p.read_text()).ids() for p in html_files}
    n_img = 0
    for path in html_files:
        _, imgs, hrefs = _links(path)
        n_img += len(imgs)
        for ref in imgs + hrefs:
            u = urlparse(ref)
            assert not u.scheme and not u.netloc and not ref.startswith("/"), (path, ref)  # offline, relative
            target = (path.parent / unquote(u.path)).resolve() if u.path else path.resolve()
            assert target.exists(), (path.name, ref)
            if u.fragment:
                assert u.fragment in ids[target], (path.name, ref)
    pngs = sorted((out / "figures").glob("*.png"))
    index, imgs, hrefs = _links(out / "report" / "index.html")
    assert sorted(imgs) == [f"../figures/{p.name}" for p in pngs] and n_img == len(pngs)
    assert [text(e) for e in index.find("figcaption")] == [f"{p.stem} (PDF)" for p in pngs]
    assert {f"../figures/{p.name}" for p in (out / "figures").glob("*.pdf")} <= set(hrefs)
    # report.md: figures as image links, every relative link resolves
    md = (out / "report" / "report.md").read_text()
    assert all(f"![{p.stem}](../figures/{p.name})".replace("_", "\\_", p.stem.count("_")) in md for p in pngs)
    for target in re.findall(r"\]\(([^)#\s]+)\)", md):
        assert (out / "report" / unquote(target)).exists(), target


def test_reference_verdicts(out, report, rendered, tmp_path):
    ideal_v, testbed_v = (parse_value(rendered[p][0]["CAMPflatRangeRmse"]) for p in PROFILES)
    ref_value = round(1.05 * testbed_v.mean, 2)  # within 10 % of testbed, far from ideal
    assert abs(ideal_v.mean - ref_value) > 0.1 * ref_value
    refdir = tmp_path / "paper"
    refdir.mkdir()
    (refdir / "paper_numbers.tex").write_text(
        "% handmade reference\n"
        f"\\newcommand{{\\CAMPflatRangeRmse}}{{{ref_value:.2f}}}\n"
        "\\newcommand{\\CAMPflatN}{1}\n"
        "\\newcommand{\\CAMPnlosLos}{40.0 $\\pm$ 2.0}\n"  # no canyon run: missing on our side
        "\\newcommand{\\PaperOnlyMacro}{3.0}\n")
    root = _other_root(out, tmp_path / "out2")
    write_report(root, TEMPLATES, refdir, rel_tol=0.1)
    page = Page((root / "report" / "index.html").read_text())
    verdict = {(e["within"][-1], e["attrs"]["data-profile"]): text(e).split(" ")[0]
               for e in page.find("td") if e["attrs"].get("class") == "verdict" and "data-profile" in e["attrs"]}
    assert verdict[("macro-CAMPflatRangeRmse", "ideal")] == "outside"
    assert verdict[("macro-CAMPflatRangeRmse", "testbed")] == "within"
    assert verdict[("macro-CAMPflatN", "ideal")] == verdict[("macro-CAMPflatN", "testbed")] == "within"
    assert verdict[("macro-CAMPnlosLos", "testbed")] == "missing"
    refcell = [e for e in page.find("td") if e["attrs"].get("class") == "value reference"
               and e["within"][-1] == "macro-CAMPnlosLos"]
    assert text(refcell[0]) == "40.0 ± 2.0"
    summary = text(page.find("p", id="reference-summary")[0])
    assert "ideal: 1 within, 1 outside, 2 missing" in summary and "testbed: 2 within, 0 outside, 2 missing" in summary
    assert page.find("h3", id="reference-only") and "\\PaperOnlyMacro" in [text(e) for e in page.find("code")]
    md = (root / "report" / "report.md").read_text()
    row = next(ln for ln in md.splitlines() if ln.startswith("| `\\CAMPflatRangeRmse`"))
    assert "outside" in row and "within" in row and f"{ref_value:.2f}" in row
    assert (out / "report" / "index.html").read_bytes() == report[out / "report" / "index.html"]  # untouched


def test_two_calls_give_identical_bytes(out, report):
    again = write_report(out, TEMPLATES)
    assert {p: p.read_bytes() for p in again} == report


def test_missing_claims_and_errors(out, tmp_path):
    root = _other_root(out, tmp_path / "noclaims", ["metrics.parquet", "configs.yaml", "inputs.yaml"])
    write_report(root, TEMPLATES)
    index = (root / "report" / "index.html").read_text()
    assert "claims.csv not found: run `isac claims`" in index.replace("<code>", "`").replace("</code>", "`")
    assert "profiles.csv not found" in index
    bare = tmp_path / "bare"
    bare.mkdir()
    with pytest.raises(IntegrityError, match="rerun `isac aggregate`"):
        write_report(bare, TEMPLATES)
    with pytest.raises(ReportError, match="template folder not found"):
        write_report(root, tmp_path / "no-templates")
    with pytest.raises(ReportError, match="not a folder"):
        write_report(root, TEMPLATES, tmp_path / "no-reference")
    empty = tmp_path / "empty-ref"
    empty.mkdir()
    with pytest.raises(ReportError, match="no .*macro"):
        write_report(root, TEMPLATES, empty)
    with pytest.raises(ReportError, match="rel-tol"):
        write_report(root, TEMPLATES, rel_tol=-0.1)
    assert not (bare / "report").exists()  # nothing written on failure


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)")
def test_report_in_headless_chromium(out, report, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
    args = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"]
    pages = sorted(p for p in report if p.suffix == ".html")
    with sync_api.sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(str(tmp_path / "profile"), executable_path=CHROMIUM,
                                                    headless=True, args=args)
        remote = []
        ctx.on("request", lambda r: None if r.url.startswith("file://") else remote.append(r.url))
        page = ctx.new_page()
        n_img = 0
        for path in pages:
            page.goto(path.as_uri(), wait_until="load")
            imgs = page.evaluate("Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, "
                                 "i.naturalWidth])")
            assert all(done and width > 0 for _, done, width in imgs), (path.name, imgs)
            n_img += len(imgs)
            hrefs = page.evaluate("Array.from(document.links).map(a => a.href)")
            assert hrefs, path.name
            for h in hrefs:
                u = urlparse(h)
                assert u.scheme == "file", h
                assert Path(unquote(u.path)).exists(), (path.name, h)
                if u.fragment and u.path.endswith(".html"):
                    target = Path(unquote(u.path))
                    if target == path:
                        assert page.evaluate("id => document.getElementById(id) !== null", u.fragment), h
        # follow one macro's link from the index to its configuration's run list
        page.goto((out / "report" / "index.html").as_uri())
        page.click("#macro-CAMPflatRangeRmse td.from[data-profile='testbed'] a[href*='campaigns/']")
        page.wait_for_load_state("load")
        assert page.url.endswith("campaigns/flat_los.html#conf-testbed")
        first = page.locator("#conf-testbed a[href$='run.yaml']").first.get_attribute("href")
        assert first == "../../runs/flat_los/testbed/seed-1001/run.yaml"
        page.screenshot(path=str(tmp_path / "report.png"))
        ctx.close()
    assert n_img == len(list((out / "figures").glob("*.png"))) > 0
    assert not remote, remote  # the pages load offline


def test_signatures_and_the_falsification_table_reach_the_report(out, tmp_path):
    """The report shows `isac signatures`' rows and, once written, the falsification table with
    its verdict row; without them it says which command writes them."""
    import pandas as pd

    root = _other_root(out, tmp_path / "sig", ["metrics.parquet", "configs.yaml", "inputs.yaml"])
    write_report(root, TEMPLATES)
    index = (root / "report" / "index.html").read_text().replace("<code>", "`").replace("</code>", "`")
    assert "signatures.csv not found: run `isac signatures`" in index and "run `make mechanisms`" in index
    sig = [{"id": "range_bias", "profile": "testbed", "verdict": "holds", "measured": "-8.1", "expected": "-8 ± 25%",
            "quote": "a bias of about -8 m", "source": "main.tex:1548 (Filter Consistency)"}]
    fal = [{**r, "profile": p, "verdict": v} for r in sig for p, v in (("ideal", "does not hold"), ("cand_x", "holds"))]
    pd.DataFrame(sig).to_csv(root / "metrics" / "signatures.csv", index=False)
    pd.DataFrame(fal).to_csv(root / "metrics" / "falsification.csv", index=False)
    write_report(root, TEMPLATES)
    md = (root / "report" / "report.md").read_text()
    assert "main.tex:1548 (Filter Consistency)" in md
    assert "| **verdict** |  | falsified by 1 | survives |" in md
