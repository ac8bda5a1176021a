"""``--help`` of every command: it runs, lists what exists, and its prose is wrapped as prose."""

import inspect

import pytest
import typer.main
from typer.testing import CliRunner

from isac_cli.cli import _reflowed, app

runner = CliRunner()
COMMANDS = [c.name or c.callback.__name__.replace("_", "-") for c in app.registered_commands]


def _prose(out: str) -> list[list[str]]:
    """The paragraphs printed above the first option box, each as its lines (stripped)."""
    top = out.split("╭")[0].splitlines()
    paras, cur = [], []
    for ln in top[2:]:  # after the blank line and the usage line
        if ln.strip():
            cur.append(ln.strip())
        elif cur:
            paras.append(cur)
            cur = []
    return paras + ([cur] if cur else [])


def test_top_level_help_lists_every_command():
    res = runner.invoke(app, ["--help"], env={"COLUMNS": "80"})
    assert res.exit_code == 0
    for name in [*COMMANDS, "calibrate"]:
        assert f"│ {name} " in res.stdout, name


@pytest.mark.parametrize("name", COMMANDS)
def test_each_help_fills_its_lines_at_80_columns(name):
    """Each paragraph's lines but its last reach near the right margin: a docstring line break
    kept by the formatter would leave a short line in the middle of a paragraph."""
    res = runner.invoke(app, [name, "--help"], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    doc = _reflowed(inspect.getdoc(next(c.callback for c in app.registered_commands
                                        if (c.name or c.callback.__name__.replace("_", "-")) == name)))
    paras = _prose(res.stdout)
    assert len(paras) == len(doc.split("\n\n")), res.stdout
    for p in paras:
        for ln, nxt in zip(p, p[1:]):
            assert len(ln) + 1 + len(nxt.split()[0]) > 76, (name, ln)  # the next word would not fit


def test_reflow_joins_lines_and_keeps_paragraphs():
    assert _reflowed("One\n    two.\n\n    Three\n    four.\n") == "One two.\n\nThree four."
    assert _reflowed(None) is None


def _flat(text: str) -> str:
    for ch in "│╭╮╰╯─":
        text = text.replace(ch, " ")
    return " ".join(text.split())


def _leaves(group, path=()):
    for name, sub in group.commands.items():
        if hasattr(sub, "commands"):
            yield from _leaves(sub, (*path, name))
        else:
            yield (*path, name)


LEAVES = list(_leaves(typer.main.get_command(app)))


@pytest.mark.parametrize("path", LEAVES, ids=" ".join)
def test_every_option_help_is_printed_whole(path):
    """The help formatter reads rich markup: a bracketed unit such as ``[s]`` in an option's help
    would be taken for a style tag and vanish from the printed text."""
    cmd = typer.main.get_command(app)
    for name in path:
        cmd = cmd.commands[name]
    res = runner.invoke(app, [*path, "--help"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    out = _flat(res.stdout)
    for p in cmd.params:
        if getattr(p, "help", None):
            assert _flat(p.help) in out, (name, p.name, p.help)


@pytest.mark.parametrize("name", [*COMMANDS, "calibrate jitter", "calibrate bearing"])
def test_flags_show_no_value_type(name):
    """A flag takes no value: its row shows no ``<bool>`` (an option that takes one keeps its type)."""
    res = runner.invoke(app, [*name.split(), "--help"], env={"COLUMNS": "120"})
    assert res.exit_code == 0, res.output
    assert "<bool>" not in res.stdout
    help_row = next(ln for ln in res.stdout.splitlines() if "--help" in ln)
    assert "<" not in help_row
    if name == "run":
        assert "<int range>" in res.stdout and "<path>" in res.stdout
