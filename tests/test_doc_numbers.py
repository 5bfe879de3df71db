"""The README's and docs' result numbers are checked against a results folder (issue 27, finding 7).

A user trial found three published answers for one synthesis: the README, docs/synthesis.md and the
command itself each gave another J, and nothing compared them.  Every result number of the documents now
carries a marker naming the results file and key it comes from (``orthosis_cli/report/docnumbers.py``);
``make reproduce`` ends with the check, and these tests pin the checker and the markers themselves.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from orthosis_cli.report import docnumbers as dn

ROOT = Path(__file__).resolve().parent.parent
SHIPPED_DOCS = dn.resolve_docs(dn.DEFAULT_DOCS, ROOT)


def _results(tmp_path: Path) -> Path:
    out = tmp_path / "results"
    out.mkdir()
    summary = {"J": {"J": 4.42634}, "screen": {"passed": 28, "lowest_J": {"J": 2.45612}}, "stable": True}
    (out / "synth_mbc.json").write_text(json.dumps(summary))
    (out / "viability_mbc.json").write_text(json.dumps({"fractions": {"viable": 0.16997, "destabilised": 0.0}}))
    return out


def _doc(tmp_path: Path, text: str, name: str = "doc.md") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


SYNTH = (
    "# Synthesis\n"
    "\n"
    "| run | J chosen | lowest J | screen passed |\n"
    "| MBC | {J}<!-- result: synth_mbc.json J.J --> | {low}<!-- result: synth_mbc.json screen.lowest_J.J --> "
    "| {n}<!-- result: synth_mbc.json screen.passed --> |\n"
)


def test_a_stale_number_is_named_with_its_file_line_key_and_both_values(tmp_path: Path, capsys) -> None:
    results = _results(tmp_path)
    doc = _doc(tmp_path, SYNTH.format(J="5.785", low="2.351", n="28"))
    _, findings = dn.check(results, [doc])
    assert [(f.marker.line, f.marker.text, f.marker.key) for f in findings] == [
        (4, "5.785", "synth_mbc.json J.J"),
        (4, "2.351", "synth_mbc.json screen.lowest_J.J"),
    ]
    assert dn.main([str(results), str(doc)]) == 1
    out = capsys.readouterr()
    assert f"{doc}:4: the text says 5.785, the results say 4.426 [synth_mbc.json J.J]" in out.out
    assert f"{doc}:4: the text says 2.351, the results say 2.456 [synth_mbc.json screen.lowest_J.J]" in out.out
    assert "3 marked numbers" in out.err and "2 stale" in out.err


def test_a_doc_that_agrees_passes_at_the_precision_it_is_written(tmp_path: Path, capsys) -> None:
    results = _results(tmp_path)
    doc = _doc(
        tmp_path,
        SYNTH.format(J="4.43", low="2.456", n="28")
        + "viable: 17.0<!-- result: viability_mbc.json fractions.viable x100 -->% of the cells, "
        "destabilised 0<!-- result: viability_mbc.json fractions.destabilised x100 -->%\n",
    )
    assert dn.check(results, [doc])[1] == []
    assert dn.main([str(results), str(doc)]) == 0
    assert "5 marked numbers" in capsys.readouterr().err


@pytest.mark.parametrize(
    "marker,problem",
    [
        ("<!-- result: synth_mbc.json J.K -->", "synth_mbc.json: no key 'J.K'"),
        ("<!-- result: synth_lqr.json J.J -->", "synth_lqr.json: not in"),
        ("<!-- result: synth_mbc.json stable -->", "synth_mbc.json stable: not a number (true)"),
    ],
)
def test_a_marker_naming_a_missing_key_or_file_is_an_error(tmp_path: Path, capsys, marker: str, problem: str) -> None:
    results = _results(tmp_path)
    doc = _doc(tmp_path, f"text\nJ = 4.426{marker}\n")
    (f,) = dn.check(results, [doc])[1]
    assert f.result is None and problem in f.problem and f.marker.line == 2
    assert dn.main([str(results), str(doc)]) == 2
    assert f"{doc}:2: {problem}" in capsys.readouterr().out


@pytest.mark.parametrize(
    "line,problem",
    [
        ("J = <!-- result: synth_mbc.json J.J -->", "no number immediately before"),
        ("J = 4.426<!-- result: synth_mbc.json -->", "expected result: SOURCE SELECTOR"),
        ("J = 4.426<!-- result: synth_mbc.json J.J *100 -->", "the scale is xNUMBER"),
        ("J = 4.426<!-- result: synth_mbc.yaml J.J -->", "the source is NAME.json"),
        ("J = 4.426<!-- result: viability_mbc.h5 fractions -->", "a map's statistic is one of"),
        ("took 24 s<!-- measured: on my laptop -->", "a date (YYYY-MM-DD) and where"),
        ("```\nJ = 4.426<!-- result: synth_mbc.json J.J -->\n```", "inside a code block"),
    ],
)
def test_a_marker_that_cannot_be_read_is_an_error(tmp_path: Path, line: str, problem: str) -> None:
    with pytest.raises(dn.MarkerError, match=re.escape(problem)):
        dn.markers(_doc(tmp_path, line + "\n"))


def test_the_number_is_the_one_written_just_before_the_marker(tmp_path: Path) -> None:
    doc = _doc(
        tmp_path,
        "a -90.3<!-- result: a.json x --> b 65-414<!-- result: a.json y --> c -25.3..56.9<!-- result: a.json z -->"
        " d (+3.88<!-- result: a.json w --> per s) e 2026-12-23<!-- result: a.json v -->\n"
        "taken 117 s<!-- measured: 2026-12-23, 2-core development machine, a CI run beside it -->\n",
    )
    marks = dn.markers(doc)
    assert [m.text for m in marks if m.kind == "result"] == ["-90.3", "414", "56.9", "+3.88", "23"]
    assert marks[-1].kind == "measured" and marks[-1].note.startswith("2026-12-23")


def test_fix_writes_the_results_in_place_with_the_decimals_the_text_shows(tmp_path: Path, capsys) -> None:
    results = _results(tmp_path)
    text = SYNTH.format(J="5.79", low="2.351", n="23") + "other text 5.785 stays\n"
    doc = _doc(tmp_path, text)
    assert dn.main([str(results), str(doc), "--fix"]) == 0
    assert "fixed: " in capsys.readouterr().out
    assert doc.read_text() == SYNTH.format(J="4.43", low="2.456", n="28") + "other text 5.785 stays\n"
    assert dn.check(results, [doc])[1] == []


def test_one_result_quoted_twice_must_be_quoted_alike(tmp_path: Path) -> None:
    # the finding: before the fix the README and docs/synthesis.md gave one synthesis two answers (5.48 and
    # 5.785), the command a third; marked, the two documents alone (no results folder) already disagree
    readme = _doc(tmp_path, "| J of synthesized gains: MBC | 5.48<!-- result: synth_mbc.json J.J --> |\n", "README.md")
    synthesis = _doc(tmp_path, SYNTH.format(J="5.785", low="2.351", n="28"), "synthesis.md")
    marks = dn.markers(readme) + dn.markers(synthesis)
    (group,) = dn.disagreements(marks)
    assert [(m.path.name, m.line, m.text) for m in group] == [("README.md", 1, "5.48"), ("synthesis.md", 4, "5.785")]
    # at the coarser precision 4.43 and 4.426 are one number
    fixed = _doc(tmp_path, SYNTH.format(J="4.426", low="2.456", n="28"), "synthesis.md")
    readme.write_text("| J of synthesized gains: MBC | 4.43<!-- result: synth_mbc.json J.J --> |\n")
    assert dn.disagreements(dn.markers(readme) + dn.markers(fixed)) == []


# -- the shipped documents ------------------------------------------------------------------------------------


def _reproduce_outputs() -> list[re.Pattern[str]]:
    """The results files of make reproduce's targets ($(OUT)/...), stems and variables as wildcards."""
    makefile = (ROOT / "Makefile").read_text()
    rules = makefile.split("\nreproduce:", 1)[1].split("\nRESULTS =", 1)[0]
    names = set(re.findall(r"\$\(OUT\)/([\w%*$().-]+\.(?:json|h5))", rules))
    assert len(names) > 40, "the reproduce targets could not be read"
    pats = []
    for n in names:
        parts = re.split(r"%|\$\*|\$\(\d\)", n)
        pats.append(re.compile(r"[\w.]+".join(re.escape(p) for p in parts)))
    return pats


def _shipped_markers() -> list[dn.Marker]:
    return [m for d in SHIPPED_DOCS for m in dn.markers(d)]


def test_every_marker_of_the_shipped_docs_names_a_file_make_reproduce_writes() -> None:
    from orthosis_cli.report.paper_numbers import load_table

    outputs = _reproduce_outputs()
    ids = {n.id for g in load_table().groups for n in g.numbers}
    marks = _shipped_markers()
    assert sum(m.kind == "result" for m in marks) >= 100
    bad = []
    for m in marks:
        if m.kind != "result":
            continue
        if m.source.startswith("paper:"):
            ok = m.source.removeprefix("paper:") in ids
        else:
            # the fraction of the possible is measured on savable.h5's grid: only the sav_cmp_* maps share it
            on_savable_grid = m.selector != "possible" or m.source.startswith("sav_")
            ok = any(p.fullmatch(m.source) for p in outputs) and on_savable_grid
        if not ok:
            bad.append(f"{m.where}: {m.key}")
    assert bad == []


def test_every_shipped_doc_quoting_one_result_quotes_one_value() -> None:
    split = [
        "; ".join(f"{m.path.relative_to(ROOT)}:{m.line} {m.text}" for m in g) + f" [{g[0].key}]"
        for g in dn.disagreements(_shipped_markers())
    ]
    assert split == []


def test_the_readme_and_the_synthesis_doc_quote_the_synthesis_of_make_reproduce() -> None:
    # the finding's three answers: both documents now quote synth_mbc.json, checked by make reproduce
    by_doc = {d.name: {m.key for m in dn.markers(d)} for d in SHIPPED_DOCS}
    for key in ("synth_mbc.json J.J", "synth_mbc.json screen.passed"):
        assert key in by_doc["README.md"] and key in by_doc["synthesis.md"], key
    assert "synth_mbc.json screen.lowest_J.J" in by_doc["synthesis.md"]
    # its wall time is a dated measurement, not a result
    table = (ROOT / "docs" / "synthesis.md").read_text().split("## What to expect", 1)[1]
    assert "<!-- measured: " in table and "24.3 s" not in table


def test_make_reproduce_ends_with_the_check() -> None:
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^reproduce: \$\(OUT\)/REPORT\.md \$\(DOCS_CHECKED\)$", makefile, re.M)
    assert re.search(
        r"^\$\(OUT\)/\.docs-checked: \$\(OUT\)/REPORT\.md README\.md .*\n\t\$\(CHECK_DOCS\)\n", makefile, re.M
    )
    assert re.search(r"^CHECK_DOCS = \$\(BIN\)/python -m orthosis_cli\.report\.docnumbers \$\(OUT\)", makefile, re.M)
    assert re.search(r"^DOCS_CHECKED := \$\(OUT\)/\.docs-checked$", makefile, re.M)
    assert re.search(r"^check-docs: \$\(STAMP\)\n\t\$\(CHECK_DOCS\)", makefile, re.M)
