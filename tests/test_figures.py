"""The paper's figures and tables in paper_figs/ (issue: every label, drawn from results/)."""

import ast
import json
import re
import struct

import pytest

from conftest import REPO

PAPER_TEX = REPO.parent / "shared" / "paper" / "nsea_describing_function.tex"
PNG_DPI_MIN = 200
PAPER_WIDTH_IN = 205 / 72  # every figure is drawn at the width the paper includes it at


@pytest.fixture(scope="module")
def manifest(reference):
    return json.loads((reference / "paper_figs" / "manifest.json").read_text())


@pytest.mark.skipif(not PAPER_TEX.exists(), reason="the paper's source is not beside this clone")
def test_manifest_covers_every_label_of_the_paper(manifest):
    labels = set(re.findall(r"\\label\{((?:fig|tab):[^}]+)\}", PAPER_TEX.read_text()))
    assert labels and labels <= set(manifest), sorted(labels - set(manifest))


def test_every_manifest_file_is_a_valid_figure_or_table(reference, manifest):
    for label, entry in manifest.items():
        assert entry["files"], label
        for name in entry["files"]:
            data = (reference / "paper_figs" / name).read_bytes()
            assert data, name
            if name.endswith(".pdf"):
                assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF"), name
            elif name.endswith(".png"):
                assert data[:8] == b"\x89PNG\r\n\x1a\n", name
                width = struct.unpack(">I", data[16:20])[0]
                assert width >= PAPER_WIDTH_IN * PNG_DPI_MIN, (name, width)
                assert abs(width - round(width / PAPER_WIDTH_IN / 10) * 10 * PAPER_WIDTH_IN) < 2, (name, width)  # 205 pt wide at a round dpi
        for result in entry["results"]:
            assert (reference / "results" / result).exists(), (label, result)


def test_every_figure_has_both_formats_and_both_gain_definitions(manifest):
    for label in ("fig:phsresult", "fig:fa_phs", "fig:dfsresult", "fig:fa_dfs"):
        files = manifest[label]["files"]
        stem = files[0][:-4]
        assert {f"{stem}_eq_gain_window.pdf", f"{stem}_steady_state.png"} <= set(files)


def test_tables_in_three_formats(reference):
    zcf = (reference / "paper_figs" / "zcf.tex").read_text()
    assert r"\toprule" in zcf and r"\bottomrule" in zcf and r"Input Torque Amplitude [Nm]" in zcf
    assert "| Actuator Inertia $J_{act}$ | kgm^2 | 0.005 |" in (reference / "paper_figs" / "phypara.md").read_text()


def test_report_checks_each_claim_and_lists_the_errata(reference):
    report = (reference / "paper_figs" / "REPORT.md").read_text()
    positions = [report.index(f"## {label}:") for label in ("fig:sea", "fig:nsee", "fig:fbs", "fig:phs", "tab:phypara", "fig:nseechara", "fig:phsresult", "fig:fa_phs", "fig:dfsresult", "fig:fa_dfs", "tab:zcf")]
    assert positions == sorted(positions)
    assert report.count("- Paper:") >= 9
    verdicts = re.findall(r"^  - \*\*(reproduced|partly|not reproduced|not testable)\*\*: ", report, re.M)
    assert len(verdicts) == report.count("- Paper:")
    assert "## Errata of the paper's mathematics" in report and "eq. (f1)" in report and "eq. (mac)" in report


def test_report_opens_with_the_verdicts_and_the_like_for_like_table2_sentence(reference):
    # the verdict table first, every row from claims.json, and Table II judged under one definition for both models
    report = (reference / "paper_figs" / "REPORT.md").read_text()
    doc = json.loads((reference / "results" / "claims.json").read_text())
    head = report.split("## fig:sea", 1)[0]
    assert head.index("## Verdicts") < head.index("**Table II, like for like") < head.index("| # | the paper says |")
    assert doc["table2_sentence"] in head and "the same for both models" in doc["table2_sentence"]
    rows = [line for line in head.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(doc["claims"]) >= 12
    assert all(c["verdict"] in ("reproduced", "partly", "not reproduced", "not testable") for c in doc["claims"])
    # the Table I actuator: the claim that the two models agree within 1 Hz does not hold like for like
    assert doc["table2_verdict"] == "not reproduced"
    beyond = report.split("# Beyond the paper", 1)[1]
    assert "Steady-state 0 dB bandwidth of the exact model" in beyond and "closed-loop -3 dB bandwidth" in beyond


def _imports(path, seen=None):
    seen = set() if seen is None else seen
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for name in names:
            target = REPO / (name.replace(".", "/") + ".py")
            if target.is_file() and target not in seen:
                seen.add(target)
                _imports(target, seen)
    return {str(p.relative_to(REPO)) for p in seen}


@pytest.mark.parametrize("module", sorted(p.name for p in (REPO / "pipeline" / "figures").glob("*.py")))
def test_figures_never_simulate(module):
    # plotting reads results/ only: no figure module reaches the integrator or a sweep
    imported = _imports(REPO / "pipeline" / "figures" / module)
    assert not imported & {"pipeline/simulate.py", "pipeline/sweep.py", "pipeline/traces.py", "pipeline/reference.py"}


DRAWN = sorted(p.stem for p in (REPO / "pipeline" / "figures").glob("*.py") if "\ndef draw(" in p.read_text())


@pytest.mark.parametrize("module", DRAWN)
def test_figure_is_legible_at_the_papers_width(reference, paper, module):
    # drawn from the reference results: at 205 pt wide every text is >= 7 pt, inside the figure, and no two collide
    import importlib

    import legibility
    from pipeline.figures import style

    figures = importlib.import_module(f"pipeline.figures.{module}").draw(paper, reference / "results")
    for stem, fig in figures.items():
        found = legibility.problems(fig)
        style.plt.close(fig)
        assert found == [], (stem, found)


@pytest.mark.skipif(not PAPER_TEX.exists(), reason="the paper's source is not beside this clone")
def test_the_numbering_is_the_papers():
    # equations and figures are numbered in the order the source labels them
    import tomllib

    numbering = tomllib.loads((REPO / "data" / "paper.toml").read_text())["numbering"]
    labels = re.findall(r"\\label\{(eq|fig):(\w+)\}", PAPER_TEX.read_text())
    assert [name for kind, name in labels if kind == "eq"] == numbering["equations"]
    assert [name for kind, name in labels if kind == "fig" and "Nm" not in name] == numbering["figures"]
