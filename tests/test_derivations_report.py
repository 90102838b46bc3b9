"""The verification report: every labelled equation, errata first."""

import re

import pytest
import sympy as sp
from conftest import REPO

from derivations import crosscheck, report
from derivations import findings as findings_mod
from derivations.finding import DISCREPANCY, UNPROVEN, dumps, loads
from derivations.symbols import paper_symbols
from pipeline.model.result_names import SHARED_FOLDER

PAPER_TEX = REPO.parent / "shared" / "paper" / "nsea_describing_function.tex"
ERRATA = {"wsat", "kdes", "mac", "fe", "f1", "f2", "lpv"}


@pytest.fixture(scope="module")
def built(paper, findings):
    return report.render(list(findings.values()), paper)


def test_findings_json_keeps_every_finding_whole(findings):
    # derivations.report renders from findings.json, written once for every params file:
    # what it reads back is what SymPy found, field for field
    assert loads(dumps(list(findings.values()))) == list(findings.values())


def test_closed_forms_json_holds_the_derived_closed_forms():
    # derivations.report evaluates the closed forms the params-free stage wrote
    # (closed_forms.json) instead of deriving them again: each is the derived
    # one, their difference simplifying to 0
    S = paper_symbols()
    derived = crosscheck.closed_forms(S)
    shared = crosscheck.loads_closed_forms((REPO / SHARED_FOLDER / "closed_forms.json").read_text(encoding="utf-8"))
    assert list(shared) == list(derived) == ["int b11", "int b12", "b1 / (n k_s beta)"]
    for name in derived:
        assert sp.simplify(shared[name] - derived[name]) == 0, name


def test_the_report_from_the_shared_closed_forms_is_the_derived_ones(built, findings, paper):
    shared = crosscheck.loads_closed_forms((REPO / SHARED_FOLDER / "closed_forms.json").read_text(encoding="utf-8"))
    assert report.render(list(findings.values()), paper, shared) == built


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
