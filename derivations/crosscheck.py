"""Cross-checks that do not trust the derivation: 30-digit quadrature.

Each closed-form integral of Sec. III is compared, at a few (alpha, A)
points, with mpmath's tanh-sinh quadrature of the integral as defined, at
40 working digits.
"""

import json

import mpmath as mp
import sympy as sp

from derivations import describing, residues

DIGITS = 40
TOLERANCE = mp.mpf(10) ** -30


def _integrands(alpha, A):
    """{name: (integrand of phi, closed form)} at one (alpha, A), as mpmath."""
    law = lambda th: th**3 / (alpha + th**2)  # noqa: E731  eq. (mac) / (n k_s beta)
    root = mp.sqrt(alpha + A**2)
    return {
        "a0 = (1/pi) int tau": (lambda p: law(A * mp.sin(p)) / mp.pi, mp.mpf(0)),
        "a1 = (1/pi) int tau cos": (lambda p: law(A * mp.sin(p)) * mp.cos(p) / mp.pi, mp.mpf(0)),
        "int b11": (lambda p: 1 / (root + A * mp.cos(p)), None),
        "int b12": (lambda p: 1 / (root - A * mp.cos(p)), None),
        "b1 / (n k_s beta)": (lambda p: law(A * mp.sin(p)) * mp.sin(p) / mp.pi, None),
    }


def closed_forms(S):
    """{name: closed form} of the integrals whose value the quadrature is compared with: params-free SymPy work.

    derivations.findings writes them once for every params file
    (``dumps_closed_forms``); derivations.report reads them back.
    """
    closed_b = residues.integrals(S)
    return {
        "int b11": closed_b["b11"],
        "int b12": closed_b["b12"],
        "b1 / (n k_s beta)": describing.b1_closed_form(S) / (S.n * S.k_s * S.beta),
    }


def dumps_closed_forms(forms):
    """JSON text of ``closed_forms``: each as sympy.srepr."""
    return json.dumps({name: sp.srepr(expr) for name, expr in forms.items()}, indent=1) + "\n"


def loads_closed_forms(text):
    """The closed forms of a ``dumps_closed_forms`` text (SymPy may hold a product in its canonical order, not the one it was derived in)."""
    return {name: sp.sympify(code) for name, code in json.loads(text).items()}


def quadrature_rows(S, points, closed=None):
    """Closed forms against quadrature at each (alpha, A) in ``points``.

    ``closed``: ``closed_forms(S)``, derived here if not given.

    Returns
    -------
    list of (name, alpha, A, closed, quadrature, abs difference), mpf values
    """
    closed = closed_forms(S) if closed is None else closed
    rows = []
    with mp.workdps(DIGITS):
        for alpha, A in points:
            alpha, A = mp.mpf(alpha), mp.mpf(A)
            at = {S.alpha: sp.Float(alpha, DIGITS), S.A: sp.Float(A, DIGITS)}
            for name, (f, value) in _integrands(alpha, A).items():
                if value is None:
                    value = mp.mpf(str(sp.N(closed[name].subs(at), DIGITS)))
                quad = mp.quad(f, mp.linspace(-mp.pi, mp.pi, 5))
                rows.append((name, alpha, A, value, quad, abs(value - quad)))
    return rows
