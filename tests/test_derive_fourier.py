"""Sec. III, symbolically: eqs. fe, fe2, a1, a1_3, b1."""

import mpmath as mp
import pytest
import sympy as sp

from derivations import crosscheck, fourier
from derivations.finding import APPROXIMATION, DISCREPANCY, EXACT, is_zero
from derivations.symbols import paper_symbols

S = paper_symbols()
phi, A = S.phi, S.A
law = lambda th: fourier.mac_law(S, th)  # noqa: E731


def test_erratum_fe_missing_harmonic_index(findings):
    # eq. (fe) as printed puts every term at omega; sin^3 needs sin(3 omega t)
    b3 = sp.integrate(sp.sin(phi) ** 3 * sp.sin(3 * phi), (phi, -sp.pi, sp.pi)) / sp.pi
    assert b3 == sp.Rational(-1, 4)
    assert findings["fe"].verdict == DISCREPANCY and findings["fe"].kind == "typo"


def test_fe2_is_first_harmonic_truncation(findings):
    # the dropped b_3 of the cubic leading term is -(n k_s beta / alpha) A^3 / 4
    cubic = S.n * S.k_s * S.beta / S.alpha * (A * sp.sin(phi)) ** 3
    b3 = sp.integrate(cubic * sp.sin(3 * phi), (phi, -sp.pi, sp.pi)) / sp.pi
    assert is_zero(b3 + S.n * S.k_s * S.beta * A**3 / (4 * S.alpha))
    assert findings["fe2"].verdict == APPROXIMATION


def test_a0_integrand_is_odd():
    # a_0 = 0: tau(A sin(-phi)) = -tau(A sin(phi))
    assert is_zero(law(A * sp.sin(-phi)) + law(A * sp.sin(phi)))


def test_a1_vanishes_for_any_law():
    # eq. (a1): phi -> pi - phi flips f(A sin phi) cos phi for any f
    f = sp.Function("f")
    assert sp.expand(f(A * sp.sin(sp.pi - phi)) * sp.cos(sp.pi - phi) + f(A * sp.sin(phi)) * sp.cos(phi)) == 0
    assert sp.integrate(law(A * sp.sin(phi)) * sp.cos(phi), (phi, -sp.pi, sp.pi)) == 0


def test_a1_3_substitution_is_sound(findings):
    # eq. (a1_3): d/dphi G(sin phi) = g(sin phi) cos phi, G(sin pi) = G(sin(-pi))
    x = sp.Symbol("x", real=True)
    g = (A * x) ** 3 / (S.alpha + (A * x) ** 2)
    G = sp.integrate(g, x)
    assert is_zero(sp.diff(G.subs(x, sp.sin(phi)), phi) - g.subs(x, sp.sin(phi)) * sp.cos(phi))
    assert findings["a1_3"].verdict == EXACT


def test_b1_decomposition():
    # eq. (b1): braces = (A sin)^4 / (A (alpha + A^2 sin^2))
    assert fourier.b1_decomposition_holds(S)


def test_verdicts(findings):
    assert findings["a1"].verdict == EXACT and findings["b1"].verdict == EXACT


@pytest.mark.parametrize("alpha, amp", [(0.642857142857143, 0.1), (0.642857142857143, 0.35), (1, 3)])
def test_coefficients_against_quadrature(alpha, amp):
    rows = crosscheck.quadrature_rows(S, [(alpha, amp)])
    assert {name for name, *_ in rows} >= {"a0 = (1/pi) int tau", "a1 = (1/pi) int tau cos", "b1 / (n k_s beta)"}
    for name, *_, diff in rows:
        assert diff < crosscheck.TOLERANCE, name
    with mp.workdps(40):
        b1 = next(c for name, _, _, c, _, _ in rows if name.startswith("b1"))
        assert b1 > 0  # the fundamental is in phase with theta
