"""The macro-name contract: render-tex writes every numbers file of the paper with exactly the
paper's macro names, in the paper's order (tests/contract/paper_macros.yaml, taken from the paper's
``*_numbers.tex`` files: the names are facts, the values are held out)."""

import re

import pandas as pd
import pytest
import yaml

from conftest import ROOT

CONTRACT = yaml.safe_load((ROOT / "tests" / "contract" / "paper_macros.yaml").read_text())
MACRO = re.compile(r"\\newcommand\{\\([A-Za-z]+)\}")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    from isac_cli.report.aggregate import TIDY_COLUMNS
    from isac_cli.report.render import render_all

    out = tmp_path_factory.mktemp("tex")
    _, missing = render_all(pd.DataFrame(columns=TIDY_COLUMNS), ROOT / "templates", out)
    return out, set(missing)


@pytest.mark.parametrize("name", sorted(CONTRACT))
def test_numbers_file_defines_exactly_the_papers_macros(rendered, name):
    out, missing = rendered
    names = MACRO.findall((out / name).read_text())
    assert names == CONTRACT[name]
    # with no runs, every macro is undetermined (rendered ??), none filled from elsewhere
    assert set(names) <= missing


def test_contract_covers_the_papers_numbers_files():
    assert len(CONTRACT) == 9 and sum(map(len, CONTRACT.values())) == 183
    assert all(len(v) == len(set(v)) for v in CONTRACT.values())


@pytest.mark.parametrize("expr", ["cmd.__globals__", "family.__func__.__globals__['__builtins__']",
                                  "().__class__.__base__.__subclasses__()"])
def test_templates_render_sandboxed(tmp_path, expr):
    """A template cannot reach Python internals (jinja2's SandboxedEnvironment): one TemplateError
    naming the template, and nothing written."""
    from isac_cli.report.aggregate import TIDY_COLUMNS
    from isac_cli.report.render import TemplateError, render_all

    tpl = tmp_path / "tpl"
    tpl.mkdir()
    (tpl / "evil_numbers.tex.j2").write_text("{{ " + expr + " }}\n")
    with pytest.raises(TemplateError, match=r"evil_numbers.tex.j2: .*(unsafe|not safely|access)"):
        render_all(pd.DataFrame(columns=TIDY_COLUMNS), tpl, tmp_path / "tex")
    assert not (tmp_path / "tex").exists()
