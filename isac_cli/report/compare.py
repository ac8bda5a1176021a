"""``isac compare``: this reproduction's numbers files against a reference set (e.g. the paper's).

Both sides are directories of ``*.tex`` numbers files of ``\\newcommand{\\Name}{value}`` lines.
A value is ``m``, ``m $\\pm$ s`` or text (a verdict); ``\\textbf{??}`` or ``??`` is missing.
Per macro present on both sides: reference, reproduction, difference, and whether the
reproduction lies within tolerance of the reference, where the tolerance is the larger of
twice the reproduction's sd (when it prints one) and ``rel_tol * |reference|``. Text values
must match exactly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

NUMBER = re.compile(r"^\s*([-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)\s*(?:\$\\pm\$\s*([-+]?\d+(?:\.\d*)?))?\s*\\?%?\s*$")
MISSING_VALUES = {r"\textbf{??}", "??", ""}


@dataclass(frozen=True)
class Value:
    text: str
    mean: float = float("nan")
    sd: float = float("nan")

    @property
    def missing(self) -> bool:
        return self.text.strip() in MISSING_VALUES

    @property
    def numeric(self) -> bool:
        return np.isfinite(self.mean)


def parse_value(text: str) -> Value:
    m = NUMBER.match(text)
    if not m:
        return Value(text.strip())
    return Value(text.strip(), float(m.group(1)), float(m.group(2)) if m.group(2) else float("nan"))


DEFINITION = re.compile(r"\\newcommand\{\\([A-Za-z]+)\}\{")
COMMENT = re.compile(r"(?<!\\)%")


def definitions(text: str) -> list[tuple[str, str]]:
    """Every ``\\newcommand{\\Name}{value}`` of a TeX text, in order, ``value`` read up to its
    matching brace (several definitions may share a line; ``%`` comments are skipped)."""
    out = []
    for line in text.splitlines():
        m = COMMENT.search(line)
        code = line[:m.start()] if m else line
        pos = 0
        while (d := DEFINITION.search(code, pos)) is not None:
            depth, i = 1, d.end()
            while i < len(code) and depth:
                depth += {"{": 1, "}": -1}.get(code[i], 0) if code[i - 1] != "\\" else 0
                i += 1
            if depth:  # unbalanced: not a definition this reader can trust
                break
            out.append((d.group(1), code[d.end():i - 1]))
            pos = i
    return out


def read_numbers(folder: Path) -> dict[str, tuple[str, Value]]:
    """``{macro: (file name, value)}`` over every ``*.tex`` in ``folder``."""
    out: dict[str, tuple[str, Value]] = {}
    for f in sorted(Path(folder).glob("*.tex")):
        for name, value in definitions(f.read_text(encoding="utf-8", errors="replace")):
            out[name] = (f.name, parse_value(value))
    return out


@dataclass(frozen=True)
class Row:
    macro: str
    file: str
    reference: str
    reproduction: str
    difference: float
    tolerance: float
    verdict: str  # "within", "outside", "missing", "text-match", "text-differs"


def compare(reference: dict, reproduction: dict, rel_tol: float = 0.1) -> list[Row]:
    """One row per macro of the reference (in its order)."""
    rows = []
    for name, (fname, ref) in reference.items():
        got = reproduction.get(name, (fname, Value("??")))[1]
        if ref.missing or got.missing:
            rows.append(Row(name, fname, ref.text, got.text, float("nan"), float("nan"), "missing"))
            continue
        if ref.numeric and got.numeric:
            diff = got.mean - ref.mean
            tol = max(2 * got.sd if np.isfinite(got.sd) else 0.0, rel_tol * abs(ref.mean))
            rows.append(Row(name, fname, ref.text, got.text, diff, tol, "within" if abs(diff) <= tol else "outside"))
        else:
            same = ref.text == got.text
            rows.append(Row(name, fname, ref.text, got.text, float("nan"), float("nan"),
                            "text-match" if same else "text-differs"))
    return rows


def summary(rows: list[Row]) -> dict[str, int]:
    out = {k: 0 for k in ("within", "outside", "missing", "text-match", "text-differs")}
    for r in rows:
        out[r.verdict] += 1
    return out


def to_markdown(rows: list[Row]) -> str:
    lines = ["| macro | file | reference | reproduction | difference | tolerance | verdict |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    f = lambda x: "" if not np.isfinite(x) else f"{x:.4g}"
    for r in rows:
        lines.append(f"| {r.macro} | {r.file} | {r.reference} | {r.reproduction} | {f(r.difference)} | "
                     f"{f(r.tolerance)} | {r.verdict} |")
    s = summary(rows)
    lines.append("")
    lines.append(", ".join(f"{v} {k}" for k, v in s.items()) + f" of {len(rows)} macros")
    return "\n".join(lines) + "\n"


def to_csv(rows: list[Row]) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["macro", "file", "reference", "reproduction", "difference", "tolerance", "verdict"])
    for r in rows:
        w.writerow([r.macro, r.file, r.reference, r.reproduction, r.difference, r.tolerance, r.verdict])
    return buf.getvalue()
