"""Stage: the reviewer's verification of the paper, as Markdown and LaTeX.

Reads every equation's Finding from ``findings.json``, and the closed
forms its quadrature cross-checks evaluate from ``closed_forms.json``
(derivations.findings: SymPy's work, done once for every params file),
then writes ``derivations.md``, its LaTeX twin ``derivations.tex`` and
``derivations.json`` (each equation's label, title, verdict and kind, for
the claims stage): the errata first, then each labelled equation in paper
order with the printed form, SymPy's result, the verdict and the
identities it rests on, then the numbers that depend on the params file
(the Maclaurin law's error over the design range, the design claim of
Sec. IV-A) and the quadrature cross-checks.
"""

import json

import mpmath as mp
import sympy as sp

from derivations import crosscheck, maclaurin
from derivations.finding import DISCREPANCY, loads
from derivations.symbols import paper_symbols
from pipeline.build import markdown as markdown_pieces
from pipeline.build import stage
from pipeline.model.published import PAPER

WRITES = {
    (
        "derivations.md",
        "derivations.tex",
        "derivations.json",
    ): "SymPy's verification of every labelled equation of Secs. II-IV: errata first, then each equation's printed form, derived form, verdict and proven identities, the Maclaurin law's error over the design range and the quadrature cross-checks; the `.json` lists each equation's label, title, verdict, kind, detail and printed and corrected forms (REPORT.md renders the errata from it)",
}
READS = ("findings.json", "closed_forms.json")


def params_numbers(S, params, closed=None):
    """Numbers of the params actuator, computed from the printed laws in mpmath; ``closed``: crosscheck.closed_forms, derived if not given."""
    nsee = params.nsee
    values = {S.n: nsee.n_springs, S.k_s: nsee.k_s, S.R: nsee.R, S.r: nsee.r}
    tau_max = max(params.experiment.torque_amplitudes_Nm)
    theta_d, rows, worst = maclaurin.design_range_errors(S, values, tau_max)
    with mp.workdps(30):
        f_sat = mp.sqrt(tau_max / theta_d / params.actuator.J_act) / (2 * mp.pi)  # eqs. (kdes), (wsat)
    alpha = 2 * (nsee.R - nsee.r) ** 2 / (nsee.R * nsee.r)
    points = [(alpha, 0.1), (alpha, float(theta_d)), (1, 3)]
    return dict(
        tau_max=tau_max,
        theta_d=theta_d,
        rows=rows,
        worst=worst,
        f_sat=f_sat,
        quad=crosscheck.quadrature_rows(S, points, closed),
    )


def _n(x, digits=6):
    return mp.nstr(x, digits)


def _tex_text(text):
    """Escape plain text for LaTeX."""
    for a, b in (
        ("\\", r"\textbackslash{}"),
        ("_", r"\_"),
        ("^", r"\^{}"),
        ("%", r"\%"),
        ("&", r"\&"),
        ("#", r"\#"),
        ("~", r"\~{}"),
        ("$", r"\$"),
    ):
        text = text.replace(a, b)
    return text


def _record(f):
    """What derivations.json keeps of a finding: enough for a report to print it."""
    return {
        "label": f.label,
        "title": f.title,
        "verdict": f.verdict,
        "kind": f.kind,
        "detail": f.detail,
        "printed": f.printed,
        "corrected": f.corrected,
    }


def markdown(findings, numbers, params, claim):
    errata = [f for f in findings if f.verdict == DISCREPANCY]
    out = [
        "# Verification of the paper's mathematics",
        "",
        f"Hirao et al., *Frequency Domain Analysis of Nonlinear Series Elastic Actuator via Describing Function*, ROBIO 2023, Secs. II-IV, re-derived with SymPy {sp.__version__} by `derivations/` (written by `make`; params: `{params.source}`).",
        "",
        "Each verdict rests on identities SymPy proved exactly (a difference reduced to 0, or a series "
        "compared term by term) under the stated assumptions (all lengths, rates and amplitudes positive, "
        "R > r): **exact** means the printed expression is identical to the derived one; **approximation** "
        "gives the order and the error term; **discrepancy** names what is wrong (typo, sign, notation, "
        "missing factor) and gives the corrected form.",
        "",
        f"## Errata ({len(errata)})",
        "",
    ]
    for i, f in enumerate(errata, 1):
        out += markdown_pieces.erratum(i, _record(f))
    out += ["## Summary", "", "| eq. | what | verdict |", "|---|---|---|"]
    out += [f"| ({f.label}) | {f.title} | {f.verdict} |" for f in findings]
    out += ["", "## Equations, in paper order", ""]
    for f in findings:
        out += [
            f"### eq. ({f.label}): {f.title}",
            "",
            "Printed:",
            f"$$ {f.printed} $$",
            "SymPy:",
            f"$$ {f.derived} $$",
            f"**Verdict: {f.verdict}{' (' + f.kind + ')' if f.kind else ''}.** {f.detail}",
            "",
        ]
        if f.corrected:
            out += ["Corrected:", f"$$ {f.corrected} $$", ""]
        if f.checks:
            out += [f"- proven: {name}" if ok else f"- NOT proven: {name}" for name, ok in f.checks] + [""]
        if f.label == "mac":
            out += _md_design_range(numbers)
        if f.label == "kdes":
            out += _md_design_claim(numbers, claim)
    out += [
        "## Cross-checks by quadrature",
        "",
        f"Closed forms against mpmath tanh-sinh quadrature of the defining integrals at {crosscheck.DIGITS} digits (pass: difference below {_n(crosscheck.TOLERANCE, 2)}).",
        "",
        "| integral | alpha | A [rad] | closed form | quadrature | difference |",
        "|---|---|---|---|---|---|",
    ]
    out += [
        f"| {name} | {_n(a)} | {_n(A)} | {_n(c, 15)} | {_n(q, 15)} | {_n(d, 2)} |"
        for name, a, A, c, q, d in numbers["quad"]
    ]
    return "\n".join(out) + "\n"


def _md_design_range(numbers):
    theta_w, err_w = numbers["worst"]
    lines = [
        f"For the params actuator, over the design range 0 < theta <= theta_d = {_n(numbers['theta_d'])} rad "
        f"(the exact deflection at the largest amplitude, {numbers['tau_max']:g} N m), eq. (mac) overestimates "
        f"the exact torque by at most {_n(100 * err_w, 4)} % (at {_n(theta_w)} rad):",
        "",
        "| theta [rad] | (tau_mac - tau_ns)/tau_ns |",
        "|---|---|",
    ]
    lines += [
        f"| {_n(t)} | {_n(100 * e, 4)} %{' (beyond theta_d)' if t > numbers['theta_d'] else ''} |"
        for t, e in numbers["rows"]
    ]
    return lines + [""]


def _md_design_claim(numbers, claim):
    return [
        f"For the params actuator at the largest amplitude {numbers['tau_max']:g} N m: the exact deflection is "
        f"{_n(numbers['theta_d'])} rad, so eq. (kdes) gives the secant k_sea = {_n(numbers['tau_max'] / numbers['theta_d'])} "
        f"N m/rad and eq. (wsat) a saturation frequency of {_n(numbers['f_sat'], 4)} Hz. The paper's claim for its "
        f"Table I actuator (Sec. IV-A): more than {claim['saturation_freq_more_than_Hz']} Hz at "
        f"+-{claim['torque_amplitude_Nm']} N m.",
        "",
    ]


def latex(findings, numbers, params, claim):
    errata = [f for f in findings if f.verdict == DISCREPANCY]
    out = [
        r"\documentclass{article}",
        r"\usepackage{amsmath,amssymb,booktabs}",
        r"\begin{document}",
        r"\section*{Verification of the paper's mathematics}",
        _tex_text(
            f"Hirao et al., Frequency Domain Analysis of Nonlinear Series Elastic Actuator via Describing Function, ROBIO 2023, Secs. II-IV, re-derived with SymPy {sp.__version__} (params: {params.source})."
        ),
        rf"\subsection*{{Errata ({len(errata)})}}",
        r"\begin{enumerate}",
    ]
    for f in errata:
        out += [
            rf"\item \textbf{{eq.~({_tex_text(f.label)})}}, {_tex_text(f.title)}: {_tex_text(f.kind)}. {_tex_text(f.detail)}",
            r"Printed: \[ " + f.printed + r" \]",
            r"Corrected: \[ " + f.corrected + r" \]",
        ]
    out += [
        r"\end{enumerate}",
        r"\subsection*{Summary}",
        r"\begin{tabular}{lll}",
        r"\toprule",
        r"eq. & what & verdict \\",
        r"\midrule",
    ]
    out += [rf"({_tex_text(f.label)}) & {_tex_text(f.title)} & {_tex_text(f.verdict)} \\" for f in findings]
    out += [r"\bottomrule", r"\end{tabular}", r"\subsection*{Equations, in paper order}"]
    for f in findings:
        out += [
            rf"\subsubsection*{{eq.~({_tex_text(f.label)}): {_tex_text(f.title)}}}",
            r"Printed: \[ " + f.printed + r" \]",
            r"SymPy: \[ " + f.derived + r" \]",
            rf"\textbf{{Verdict: {_tex_text(f.verdict + (' (' + f.kind + ')' if f.kind else ''))}.}} {_tex_text(f.detail)}",
        ]
        if f.corrected:
            out.append(r"Corrected: \[ " + f.corrected + r" \]")
        if f.checks:
            out += (
                [r"\begin{itemize}"]
                + [rf"\item {'proven' if ok else 'NOT proven'}: {_tex_text(name)}" for name, ok in f.checks]
                + [r"\end{itemize}"]
            )
        if f.label in ("mac", "kdes"):
            block = _md_design_range(numbers) if f.label == "mac" else _md_design_claim(numbers, claim)
            out += [_tex_text(line) for line in block if not line.startswith("|")]
            if f.label == "mac":
                out += [
                    r"\begin{tabular}{ll}",
                    r"\toprule",
                    r"$\theta$ [rad] & $(\tau_{mac} - \tau_{ns})/\tau_{ns}$ \\",
                    r"\midrule",
                ]
                out += [rf"{_n(t)} & {_n(100 * e, 4)}\,\% \\" for t, e in numbers["rows"]]
                out += [r"\bottomrule", r"\end{tabular}"]
    out += [
        r"\subsection*{Cross-checks by quadrature}",
        r"\begin{tabular}{llllll}",
        r"\toprule",
        r"integral & $\alpha$ & $A$ & closed form & quadrature & difference \\",
        r"\midrule",
    ]
    out += [
        rf"{_tex_text(name)} & {_n(a)} & {_n(A)} & {_n(c, 15)} & {_n(q, 15)} & {_n(d, 2)} \\"
        for name, a, A, c, q, d in numbers["quad"]
    ]
    out += [r"\bottomrule", r"\end{tabular}", r"\end{document}"]
    return "\n".join(out) + "\n"


def render(findings, params, closed=None):
    """{filename: text} of the report on ``findings`` for ``params``; ``closed`` as params_numbers takes it."""
    numbers = params_numbers(paper_symbols(), params, closed)
    claim = PAPER["design_claim"]
    return {
        "derivations.md": markdown(findings, numbers, params, claim),
        "derivations.tex": latex(findings, numbers, params, claim),
        "derivations.json": json.dumps({"params": params.source, "findings": [_record(f) for f in findings]}, indent=1)
        + "\n",
    }


def build(params, results):
    findings = loads(stage.shared_path("findings.json").read_text(encoding="utf-8"))
    return render(
        findings,
        params,
        crosscheck.loads_closed_forms(stage.shared_path("closed_forms.json").read_text(encoding="utf-8")),
    )


if __name__ == "__main__":
    stage.main(build)
