"""Sec. II-B, symbolically: eqs. ls, Fs, tns, kns, and the pipeline's forms of them."""

import sympy as sp

from derivations import geometry
from derivations.finding import EXACT, is_zero
from derivations.symbols import paper_symbols
from pipeline.model.elastic_element import NSEE

S = paper_symbols()


def half_angle(expr):
    """cos(theta) -> 1 - 2 h^2 and sin(theta/2) -> h, sin(theta) -> sigma.

    The pipeline writes l_s with sin(theta/2); this puts both forms in the
    independent symbols h and sigma, where they must agree identically.
    """
    h, sigma = sp.symbols("h sigma", positive=True)
    expr = expr.subs(sp.cos(S.theta), 1 - 2 * sp.sin(S.theta / 2) ** 2)
    return expr.subs({sp.sin(S.theta / 2): h, sp.sin(S.theta): sigma})


def test_ls_law_of_cosines():
    # eq. (ls): |P - Q| = sqrt(R^2 + r^2 - 2 R r cos theta)
    printed = sp.sqrt(S.R**2 + S.r**2 - 2 * S.R * S.r * sp.cos(S.theta))
    assert is_zero(geometry.spring_length(S) - printed)


def test_Fs_springs_never_compress():
    # eq. (Fs): l_s^2 - (R - r)^2 = 2 R r (1 - cos theta) >= 0
    l2 = geometry.printed_spring_length(S) ** 2
    assert sp.expand(l2 - (S.R - S.r) ** 2 - 2 * S.R * S.r * (1 - sp.cos(S.theta))) == 0


def test_tns_two_routes():
    # eq. (tns): n F_s R r sin(theta)/l_s = n k_s R r (1 - (R - r)/l_s) sin(theta)
    printed = S.n * S.k_s * S.R * S.r * (1 - (S.R - S.r) / geometry.printed_spring_length(S)) * sp.sin(S.theta)
    assert is_zero(geometry.torque_from_forces(S) - printed)
    assert is_zero(geometry.torque_from_energy(S) - printed)


def test_kns_closed_form():
    # eq. (kns): d tau_ns/d theta
    assert is_zero(sp.diff(geometry.printed_torque(S), S.theta) - geometry.stiffness_closed_form(S))


def test_verdicts(findings):
    assert [findings[x].verdict for x in ("ls", "Fs", "tns", "kns")] == [EXACT] * 4


# -- the numeric code evaluates these very expressions ----------------------

SYM = NSEE(S.n, S.k_s, S.R, S.r)


def test_pipeline_spring_length_is_eq_ls():
    assert is_zero(half_angle(SYM.spring_length(S.theta, xp=sp) - geometry.printed_spring_length(S)))


def test_pipeline_spring_force_is_eq_Fs():
    printed = S.k_s * (geometry.printed_spring_length(S) - (S.R - S.r))
    assert is_zero(half_angle(SYM.spring_force(S.theta, xp=sp) - printed))


def test_pipeline_torque_is_eq_tns():
    assert is_zero(half_angle(SYM.torque(S.theta, xp=sp) - geometry.printed_torque(S)))


def test_pipeline_stiffness_is_eq_kns():
    assert is_zero(half_angle(SYM.stiffness(S.theta, xp=sp) - geometry.stiffness_closed_form(S)))
