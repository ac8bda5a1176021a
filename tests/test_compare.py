import pytest
from typer.testing import CliRunner

from isac_cli.cli import app
from isac_cli.report.compare import compare, parse_value, read_numbers, summary

runner = CliRunner()


def _write(d, name, lines):
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_text("\n".join(f"\\newcommand{{\\{k}}}{{{v}}}" for k, v in lines.items()) + "\n")


def test_parse_values():
    v = parse_value("8.66 $\\pm$ 0.04")
    assert (v.mean, v.sd) == (8.66, 0.04)
    assert parse_value("100").mean == 100 and parse_value("consistent").text == "consistent"
    assert parse_value("\\textbf{??}").missing and not parse_value("1.0").missing


def test_tolerance_is_the_larger_of_two_sd_and_the_relative_flag(tmp_path):
    ref = {"A": "10.0", "B": "10.0", "C": "10.0", "D": "conservative", "E": "??", "F": "5"}
    rep = {"A": "10.9 $\\pm$ 0.1",   # |d| 0.9 <= max(0.2, 1.0): within (relative flag)
           "B": "11.5 $\\pm$ 0.8",   # |d| 1.5 <= max(1.6, 1.0): within (2 sd)
           "C": "11.5 $\\pm$ 0.2",   # |d| 1.5 >  max(0.4, 1.0): outside
           "D": "consistent", "E": "3.0", "F": "5.4"}
    _write(tmp_path / "ref", "x_numbers.tex", ref)
    _write(tmp_path / "rep", "x_numbers.tex", rep)
    rows = compare(read_numbers(tmp_path / "ref"), read_numbers(tmp_path / "rep"), rel_tol=0.1)
    v = {r.macro: r.verdict for r in rows}
    assert v == {"A": "within", "B": "within", "C": "outside", "D": "text-differs", "E": "missing", "F": "within"}
    assert [r.macro for r in rows] == list(ref)
    c = {r.macro: r for r in rows}
    assert c["C"].difference == pytest.approx(1.5) and c["C"].tolerance == pytest.approx(1.0)
    assert c["B"].tolerance == pytest.approx(1.6)
    assert summary(rows) == {"within": 3, "outside": 1, "missing": 1, "text-match": 0, "text-differs": 1}
    # a tighter relative flag moves A outside
    assert {r.macro: r.verdict for r in compare(read_numbers(tmp_path / "ref"), read_numbers(tmp_path / "rep"),
                                                 rel_tol=0.01)}["A"] == "outside"


def test_compare_command_markdown_and_csv(tmp_path):
    _write(tmp_path / "ref", "a.tex", {"X": "1.0", "Y": "2.0"})
    _write(tmp_path / "out" / "tex", "a.tex", {"X": "1.05 $\\pm$ 0.01", "Y": "3.0"})
    res = runner.invoke(app, ["compare", "--reference", str(tmp_path / "ref"), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    assert "| X | a.tex | 1.0 | 1.05 $\\pm$ 0.01 |" in res.output and "1 within, 1 outside" in res.output
    res = runner.invoke(app, ["compare", "--reference", str(tmp_path / "ref"), "--out", str(tmp_path / "out"),
                              "--format", "csv"])
    assert res.output.splitlines()[0] == "macro,file,reference,reproduction,difference,tolerance,verdict"
    assert res.output.splitlines()[2].endswith(",outside")
    res = runner.invoke(app, ["compare", "--reference", str(tmp_path / "nowhere"), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and "nowhere" in res.output


def test_several_definitions_on_one_line_are_read_apart(tmp_path):
    """hybrid_numbers.tex puts several macros on a line: each is its own value, braces matched."""
    from isac_cli.report.compare import read_numbers

    (tmp_path / "h.tex").write_text("\\newcommand{\\MheightD}{\\textbf{??}}\\newcommand{\\MheightSDD}{3.1 $\\pm$ 0.2}"
                                    "  % \\newcommand{\\Hidden}{9}\n\\newcommand{\\Pct}{95\\%}\n")
    got = read_numbers(tmp_path)
    assert set(got) == {"MheightD", "MheightSDD", "Pct"}
    assert got["MheightD"][1].missing and (got["MheightSDD"][1].mean, got["MheightSDD"][1].sd) == (3.1, 0.2)
    assert got["Pct"][1].mean == 95.0
