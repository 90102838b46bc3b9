"""The paper's figures and tables in paper_figs/ (issue: every label, drawn from results/)."""

import io
import json
import re
import struct

import pytest
from conftest import REPO

from pipeline.build import graph
from pipeline.figures import style
from pipeline.model import numbering

PAPER_TEX = REPO.parent / "shared" / "paper" / "nsea_describing_function.tex"
PNG_DPI_MIN = 200
PAPER_WIDTH_IN = 205 / 72  # every figure is drawn at the width the paper includes it at


@pytest.fixture(scope="module")
def manifest(reference):
    return json.loads((reference / "paper_figs" / "manifest.json").read_text())


def test_the_layout_check_fails_on_figures_broken_on_purpose(reference, paper):
    # dfaccuracy.png with (a)'s legend moved over both curves, design.png with its frame on the largest amplitude's
    # markers, a note put under a legend and datasheet (d)'s legend over tick labels: each is named; the figures as
    # drawn pass (test above)
    import legibility

    from pipeline.figures import datasheet, design, dfaccuracy, style

    fig = dfaccuracy.draw(paper, reference / "results")["dfaccuracy"]
    assert not legibility.layout(fig)
    ax_a = fig.axes[0]
    ax_a.legend(loc="center right")
    assert any(p.startswith("a legend hides") for p in legibility.layout(fig)), legibility.layout(fig)
    ax_a.legend(loc="upper left")
    ax_a.text(0.05, 0.95, "a note", transform=ax_a.transAxes, va="top")
    assert "text under a legend: 'a note'" in legibility.layout(fig)
    style.plt.close(fig)
    fig = design.draw(paper, reference / "results")["design"]
    assert not legibility.layout(fig)
    ax = fig.axes[0]
    ax.set_xlim(0.0, max(paper.experiment.torque_amplitudes_Nm))
    cut = [p for p in legibility.layout(fig) if "cut by the axes frame" in p]
    assert any("'guaranteed'" in p for p in cut) and any("'best case'" in p for p in cut), cut
    style.plt.close(fig)
    # datasheet (d)'s legend in one row, wider than its axes, over the tick labels beside it
    fig = datasheet.draw(paper, reference / "results")["datasheet"]
    assert not legibility.layout(fig)
    ax_d = fig.axes[3]
    ax_d.legend(loc="upper center", ncol=5)
    assert any(p.startswith("a legend over the tick label") for p in legibility.layout(fig)), legibility.layout(fig)
    style.plt.close(fig)


def test_the_layout_check_measures_a_tick_mark_by_its_stroke_across_it():
    # a '|' tick one point inside the right frame is whole (its stroke is thin across); a disc there is cut
    import legibility

    for marker, cut in (("|", False), ("o", True)):
        fig = style.figure(1.5)
        ax = fig.subplots()
        ax.set_xlim(0.0, 1.0)
        ax.set_ylim(-1.0, 1.0)
        fig.canvas.draw()
        one_pt = (ax.transData.inverted().transform((ax.bbox.x1 - fig.dpi / 72, 0.0)))[0]
        ax.plot([one_pt], [0.0], marker, markersize=8, markeredgewidth=0.8)
        found = [p for p in legibility.layout(fig) if "cut by the axes frame" in p]
        assert bool(found) == cut, (marker, found)
        style.plt.close(fig)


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
                # 205 pt wide (or the page's width: style.page_figure) at a round dpi
                assert any(
                    width >= w * PNG_DPI_MIN and abs(width - round(width / w / 10) * 10 * w) < 2
                    for w in (PAPER_WIDTH_IN, style.PAGE_PT / 72)
                ), (name, width)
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
    positions = [
        report.index(f"## {numbering.printed(label)}:")
        for label in (
            "fig:sea",
            "fig:nsee",
            "fig:fbs",
            "fig:phs",
            "tab:phypara",
            "fig:nseechara",
            "fig:phsresult",
            "fig:fa_phs",
            "fig:dfsresult",
            "fig:fa_dfs",
            "tab:zcf",
        )
    ]
    assert positions == sorted(positions)
    assert report.count("- Paper:") >= 9
    verdicts = re.findall(r"^  - \*\*(reproduced|partly|not reproduced|not testable)\*\*: ", report, re.M)
    assert len(verdicts) == report.count("- Paper:")
    assert (
        "## Errata of the paper's mathematics" in report
        and f"eq. {numbering.eq('f1')}" in report
        and f"eq. {numbering.eq('mac')}" in report
    )


def test_report_opens_with_the_verdicts_and_the_like_for_like_table2_sentence(reference):
    # the verdict table first, every row from claims.json, and Table II judged under one definition for both models
    report = (reference / "paper_figs" / "REPORT.md").read_text()
    doc = json.loads((reference / "results" / "claims.json").read_text())
    head = report.split("## Fig. 1:", 1)[0]
    assert head.index("## Verdicts") < head.index("**Table II, like for like") < head.index("| # | the paper says |")
    assert (
        numbering.render(doc["table2_sentence"]) in head and "one definition for both models" in doc["table2_sentence"]
    )
    rows = [line for line in head.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(doc["claims"]) >= 12
    assert all(c["verdict"] in ("reproduced", "partly", "not reproduced", "not testable") for c in doc["claims"])
    # the Table I actuator: the claim that the two models agree within 1 Hz does not hold like for like
    assert doc["table2_verdict"] == "not reproduced"
    beyond = report.split("# Beyond the paper", 1)[1]
    assert "Steady-state 0 dB bandwidth of the exact model" in beyond and "closed-loop -3 dB bandwidth" in beyond


@pytest.mark.parametrize("module", sorted(p.name for p in (REPO / "pipeline" / "figures").glob("*.py")))
def test_figures_read_results_only(module):
    # plotting reads results/ and the params: no figure or report module reaches the
    # model's numerics (the params' NSEE comes with them, its laws are not called)
    path = REPO / "pipeline" / "figures" / module
    allowed = {
        "pipeline/__init__.py",
        "pipeline/model/__init__.py",
        "pipeline/build/__init__.py",
        "pipeline/build/stage.py",
        "pipeline/build/graph.py",
        "pipeline/model/numbering.py",
        "pipeline/model/published.py",
        "pipeline/model/result_names.py",
        "pipeline/build/markdown.py",
        "pipeline/model/params.py",
        "pipeline/model/budget.py",
        "pipeline/model/elastic_element.py",
        "pipeline/model/motor.py",
    }
    reached = {p for p in graph.imports(f"pipeline/figures/{module}") if not p.startswith("pipeline/figures/")}
    assert reached <= allowed, sorted(reached - allowed)
    calls = re.findall(r"\.(torque|stiffness|spring_force|spring_length|law|tension)\(", path.read_text())
    assert not calls, calls


DRAWN = sorted(s.module.rsplit(".", 1)[1] for s in graph.stages() if any(n.endswith(".png") for n in s.outputs))


@pytest.mark.parametrize("module", DRAWN)
def test_figure_is_legible_at_the_papers_width(reference, paper, module):
    # drawn from the reference results: at 205 pt wide every text is >= 7 pt, inside the figure, and no two collide
    import importlib

    import legibility

    from pipeline.figures import style

    figures = importlib.import_module(f"pipeline.figures.{module}").draw(paper, reference / "results")
    checked = set()
    for stem, fig in figures.items():
        if isinstance(fig, str) or id(fig) in checked:
            continue  # a table's text, not a figure; or a figure under a second name (a headline)
        checked.add(id(fig))
        found = legibility.problems(fig)
        style.plt.close(fig)
        assert found == [], (stem, found)


@pytest.mark.skipif(not PAPER_TEX.exists(), reason="the paper's source is not beside this clone")
def test_the_numbering_is_the_papers():
    # equations and figures are numbered in the order the source labels them
    labels = re.findall(r"\\label\{(eq|fig):(\w+)\}", PAPER_TEX.read_text())
    assert [name for kind, name in labels if kind == "eq"] == list(numbering.EQUATIONS)
    assert [name for kind, name in labels if kind == "fig" and "Nm" not in name] == list(numbering.FIGURES)


def test_reports_cite_the_printed_numbers():
    # the forms the reports write, and words that are no label left alone
    assert numbering.render(
        "eq. (tns) and eq. gain, (eq. nr), eqs. (kdes), (tns); eqs. wsat and kdes; eq. (fe2)-(f2)"
    ) == ("eq. (8) and eq. (21), (eq. (22)), eqs. (5), (8); eqs. (4) and (5); eq. (12)-(19)")
    assert (
        numbering.render("## fig:sea: see `fig:fa_phs`, Fig. nseechara and tab:zcf")
        == "## Fig. 1: see Fig. 7, Fig. 5 and Table II"
    )
    assert numbering.render("Figs. phsresult and dfsresult, Figs. phs, fbs") == "Figs. 6 and 8, Figs. 4, 3"
    assert [numbering.panel(k) for k in (0, 3, 25, 26)] == ["(a)", "(d)", "(z)", "(27)"]
    unchanged = "eq. of motion, eqs. (1)-(3), eq. dfx, Fig. 4, fa_phs_eq_gain_window.png, fig:unknown"
    assert numbering.render(unchanged) == unchanged


def test_no_report_prints_a_label_key(reference):
    # every Markdown report of the build cites equations and figures by the paper's numbers
    keys = "|".join(map(re.escape, numbering.EQUATIONS))
    label_ref = re.compile(rf"\b[Ee]qs?\. \(?(?:{keys})\b|\bFigs?\. [a-z_]+\b|\b(?:fig|tab):[a-z_]+\b")
    for path in sorted((reference / "results").glob("*.md")) + sorted((reference / "paper_figs").glob("*.md")):
        found = label_ref.findall(path.read_text())
        assert found == [], (path.name, found[:5])


@pytest.mark.parametrize(
    "family, style_", [("DejaVu Sans", "normal"), ("DejaVu Sans", "oblique"), ("DejaVu Serif", "normal")]
)
def test_embedded_fonts_are_matplotlibs_own_subsets(family, style_, monkeypatch):
    # style deletes the layout tables as a font loads, before the subsetter reads
    # them only to drop them: the subset embedded in a PDF is byte for byte the one
    # matplotlib's subsetter makes from the whole font
    from fontTools import subset
    from matplotlib import font_manager, ft2font
    from matplotlib.backends import _backend_pdf_ps

    from pipeline.figures import style

    path = font_manager.findfont(font_manager.FontProperties(family=family, style=style_), fallback_to_default=False)
    face = ft2font.FT2Font(path)
    glyphs = {face.get_char_index(ord(c)) for c in "0123456789.,-+()[] NmHzdBrads kgAVfi±θτ"}

    def subset_bytes():
        with _backend_pdf_ps.get_glyphs_subset(font_manager.FontPath(path, 0), glyphs) as s:
            return _backend_pdf_ps.font_as_file(s.font).getvalue()

    assert subset.load_font is style._load_font_without_layout
    ours = subset_bytes()
    monkeypatch.setattr(subset, "load_font", style._load_font)
    assert ours == subset_bytes()


def test_a_pdf_embeds_each_font_once():
    # with matplotlib's default ps.fonttype (3) its PDF backend cut each font
    # at 256 characters: the minus sign of a tick label and a Greek letter each
    # made a second subset of the font they are set in
    import io

    from pipeline.figures import style

    fig = style.figure(1.5)
    ax = fig.add_subplot()
    ax.plot([-2, 2], [-1, 1])
    ax.set_xlabel(r"deflection $\theta$ [rad], torque $\tau$ [N m], ±1")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="pdf")
    style.plt.close(fig)
    # a Type 0 font and its CID font name it alike
    subsets = set(re.findall(rb"/BaseFont /([A-Z]{6})\+([\w-]+)", buffer.getvalue()))
    assert sorted(name for _, name in subsets) == [b"DejaVuSans", b"DejaVuSans-Oblique"], subsets


def _two_panels(style):
    fig = style.figure(2.4)
    top, bottom = fig.subplots(2, 1)
    top.plot([1, 10], [-3, 2], label=r"$\tau_{hb}$, physical")
    top.set_ylabel(r"gain $|\tau_{hb}/\tau_{act}|$ [dB]")
    style.log_frequency_axis(bottom, 1, 100)
    bottom.set_xlabel("frequency [Hz]")
    fig.legend(loc="outside upper center", ncol=2)
    style.panel_labels([top, bottom])
    return fig


def test_the_layout_run_once_is_the_one_savefig_makes(tmp_path):
    # style.save runs the constrained layout itself (lay_out), on a PDF
    # canvas, instead of inside savefig's first draw of the figure: the PDF is
    # byte for byte the one savefig writes when it lays the figure out
    from pipeline.figures import style

    style.save(_two_panels(style), tmp_path, "f")
    fig = _two_panels(style)
    fig.savefig(tmp_path / "theirs.pdf", **style.PDF_SAVE)  # laid out by savefig, with its engine
    style.plt.close(fig)
    assert (tmp_path / "f.pdf").read_bytes() == (tmp_path / "theirs.pdf").read_bytes()


def test_a_png_is_its_pdf_rendered_and_shows_what_matplotlib_draws(tmp_path):
    # style.save's PNG is the PDF rasterised (PDFium) at PNG_DPI: the page's
    # size at that scale, and the picture matplotlib's own renderer (Agg) draws
    # of the same layout. The two measure text apart (a legend's box differs
    # by a pixel or two), so they are compared over 16 x 16 pixel blocks: two
    # different figures of fa_phs's kind differ by 5 grey levels there, the
    # paper's figures and their Agg drawings by at most 2.2
    import pypdfium2
    from PIL import Image

    from pipeline.figures import style

    style.save(_two_panels(style), tmp_path, "f")
    png = Image.open(tmp_path / "f.png")
    document = pypdfium2.PdfDocument((tmp_path / "f.pdf").read_bytes())
    width_pt, height_pt = document[0].get_size()
    document.close()
    assert (
        abs(png.size[0] - width_pt * style.PNG_DPI / 72) <= 1 and abs(png.size[1] - height_pt * style.PNG_DPI / 72) <= 1
    ), png.size
    assert tuple(round(d) for d in png.info["dpi"]) == (style.PNG_DPI, style.PNG_DPI)
    fig = _two_panels(style)
    style.lay_out(fig)
    agg = io.BytesIO()
    fig.savefig(agg, format="png", dpi=style.PNG_DPI)
    style.plt.close(fig)
    ours = (tmp_path / "f.png").read_bytes()
    assert style.block_difference(ours, agg.getvalue()) < 3.0, style.block_difference(ours, agg.getvalue())
    blank = io.BytesIO()
    Image.new("L", png.size, 255).save(blank, format="png")
    assert style.block_difference(blank.getvalue(), agg.getvalue()) > 3.0  # a picture unlike it is told apart
