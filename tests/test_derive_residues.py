"""Sec. III, symbolically: eqs. b11, b12, f1, f2 by the residue theorem."""

import pytest
import sympy as sp

from derivations import residues
from derivations.finding import DISCREPANCY, EXACT, is_zero
from derivations.symbols import paper_symbols

S = paper_symbols()
A, alpha, z = S.A, S.alpha, S.z
c = sp.sqrt(alpha / A**2 + 1)


@pytest.mark.parametrize("name, sign", [("b11", -1), ("b12", +1)])
def test_substitution_z_exp_i_phi(name, sign):
    # eqs. (b11), (b12): b dphi = -+(1/A) 2i/(z^2 +- 2 z c + 1) dz under z = e^{i phi}
    b11, b12 = residues.b11_b12(S, (z + 1 / z) / 2)
    b = b11 if name == "b11" else b12
    printed = sign * 2 * sp.I / (z**2 - sign * 2 * z * c + 1) / A
    assert is_zero((b * (-sp.I / z)).subs(sp.sqrt(alpha + A**2), A * c) - printed)


@pytest.mark.parametrize("name, printed_pole", [("f1", -c + sp.sqrt(alpha / A**2)), ("f2", c - sp.sqrt(alpha / A**2))])
def test_one_pole_inside_unit_circle(name, printed_pole):
    f = getattr(residues, name)(S)
    p_in, p_out = residues.poles(S, f)
    assert is_zero(p_in - printed_pole)
    assert is_zero(sp.expand(p_in * p_out) - 1)  # so |p_in| < 1 exactly when |p_out| > 1
    u = sp.Symbol("u", positive=True)
    assert is_zero(sp.Abs(p_out.subs(alpha, u * A**2)) - (sp.sqrt(1 + u) + sp.sqrt(u)))


@pytest.mark.parametrize(
    "name, residue, printed_value",
    [
        ("f1", sp.I * A / sp.sqrt(alpha), -2 * sp.pi * A / sp.sqrt(alpha)),
        ("f2", -sp.I * A / sp.sqrt(alpha), 2 * sp.pi * A / sp.sqrt(alpha)),
    ],
)
def test_residue_and_erratum(findings, name, residue, printed_value):
    # eqs. (f1), (f2): 2 pi i Res = printed value, but lim (z - p) f = Res, not 2 pi i Res
    f = getattr(residues, name)(S)
    p_in, _ = residues.poles(S, f)
    assert is_zero(sp.residue(f, z, p_in) - residue)
    assert is_zero(2 * sp.pi * sp.I * residue - printed_value)
    assert is_zero(printed_value / residue - 2 * sp.pi * sp.I)  # the printed chain's missing factor
    assert findings[name].verdict == DISCREPANCY and findings[name].kind == "missing factor"


def test_integrals_of_b11_b12():
    # int_{-pi}^{pi} dphi / (sqrt(alpha + A^2) +- A cos phi) = 2 pi / sqrt(alpha)
    for value in residues.integrals(S).values():
        assert is_zero(value - 2 * sp.pi / sp.sqrt(alpha))


def test_verdicts(findings):
    assert findings["b11"].verdict == EXACT and findings["b12"].verdict == EXACT
