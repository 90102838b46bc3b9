"""The record of one verified equation, and the test of an identity."""

import json
from dataclasses import dataclass, field

import sympy as sp

EXACT = "exact"
APPROXIMATION = "approximation"
DISCREPANCY = "discrepancy"
UNPROVEN = "not proven"


@dataclass(frozen=True)
class Finding:
    """What the derivation found for one labelled paper equation.

    Attributes
    ----------
    label : str
        The equation's label in the paper's source (``ls``, ``tns``, ...).
    title : str
        What the equation is.
    printed : str
        The paper's expression as printed, in LaTeX.
    derived : str
        SymPy's result, in LaTeX.
    verdict : str
        EXACT, APPROXIMATION or DISCREPANCY, decided by proven identities;
        UNPROVEN whenever any of ``checks`` failed, whatever was claimed.
    detail : str
        How it was proven; for an approximation its order and error term;
        for a discrepancy its kind (typo, sign, notation, missing factor,
        misnomer).
    kind : str
        For a discrepancy: typo, sign, notation, missing factor or misnomer
        (an approximation presented as something it is not).
    corrected : str
        For a discrepancy, the corrected form in LaTeX.
    checks : tuple of (str, bool)
        Each identity the verdict rests on and whether SymPy proved it.
    """

    label: str
    title: str
    printed: str
    derived: str
    verdict: str
    detail: str
    kind: str = ""
    corrected: str = ""
    checks: tuple = field(default=())

    def __post_init__(self):
        if not all(ok is True for _, ok in self.checks):
            object.__setattr__(self, "verdict", UNPROVEN)


def is_zero(expr):
    """True when SymPy reduces ``expr`` to exactly 0.

    Targeted canonicalisers first (cancel, then trigonometric and radical
    normal forms); ``simplify`` only as the marked last resort. A False
    means "not proven", which callers treat as "differs" only together
    with an explicit witness of the difference.
    """
    expr = sp.sympify(expr)
    for step in (sp.cancel, lambda e: sp.cancel(sp.expand_trig(e)), lambda e: sp.cancel(sp.radsimp(e))):
        if step(expr) == 0:
            return True
    return sp.simplify(expr) == 0  # fallback: simplify's output form is not guaranteed


def verdict_of(printed_equals_derived, *, approximation=False):
    """EXACT if the printed form was proven equal, else the given kind."""
    if printed_equals_derived:
        return EXACT
    return APPROXIMATION if approximation else DISCREPANCY


def tex(expr):
    """LaTeX of a SymPy expression, or a string passed through."""
    return expr if isinstance(expr, str) else sp.latex(expr)


def dumps(findings):
    """JSON text of Findings, every field of each (derivations/findings.py writes it once for every params file)."""
    return json.dumps([{**f.__dict__, "checks": [list(c) for c in f.checks]} for f in findings], indent=1) + "\n"


def loads(text):
    """The Findings of a ``dumps`` text."""
    return [Finding(**{**d, "checks": tuple(tuple(c) for c in d["checks"])}) for d in json.loads(text)]
