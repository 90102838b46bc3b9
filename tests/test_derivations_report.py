"""The verification report: every labelled equation, errata first."""

import re

import pytest
from conftest import REPO

from derivations import findings as findings_mod
from derivations import report
from derivations.finding import DISCREPANCY, UNPROVEN, dumps, loads

PAPER_TEX = REPO.parent / "shared" / "paper" / "nsea_describing_function.tex"
ERRATA = {"wsat", "kdes", "mac", "fe", "f1", "f2", "lpv"}


@pytest.fixture(scope="module")
def built(paper, findings):
    return report.render(list(findings.values()), paper)


def test_findings_json_keeps_every_finding_whole(findings):
    # derivations.report renders from findings.json, written once for every params file:
    # what it reads back is what SymPy found, field for field
    assert loads(dumps(list(findings.values()))) == list(findings.values())


def test_every_step_is_proven(findings):
    assert [f.label for f in findings.values() if f.verdict == UNPROVEN] == []


def test_errata_are_the_discrepancies(findings):
    assert {f.label for f in findings.values() if f.verdict == DISCREPANCY} == ERRATA
    assert all(f.kind and f.corrected for f in findings.values() if f.verdict == DISCREPANCY)


@pytest.mark.skipif(not PAPER_TEX.exists(), reason="the paper's source is not beside this clone")
def test_order_is_the_papers(findings):
    labels = re.findall(r"\\label\{eq:(\w+)\}", PAPER_TEX.read_text())
    assert [x for x in labels if x != "gain"] == findings_mod.PAPER_ORDER == list(findings)


def test_markdown_lists_errata_first_then_every_equation(built):
    md = built["derivations.md"]
    assert md.index("## Errata (7)") < md.index("## Summary") < md.index("## Equations, in paper order")
    positions = [md.index(f"### eq. ({label}):") for label in findings_mod.PAPER_ORDER]
    assert positions == sorted(positions)
    assert "NOT proven" not in md


def test_latex_twin_is_a_document(built):
    tex = built["derivations.tex"]
    assert tex.startswith(r"\documentclass") and tex.rstrip().endswith(r"\end{document}")
    assert tex.count(r"\subsubsection*{eq.~(") == len(findings_mod.PAPER_ORDER)
    assert tex.count(r"\begin{") == tex.count(r"\end{")
    # braces balance outside escaped ones
    bare = re.sub(r"\\[{}]", "", tex)
    assert bare.count("{") == bare.count("}")
