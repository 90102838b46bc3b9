"""Sec. III, symbolically: what eq. (mac) approximates, and how well."""

import numpy as np
import pytest
import sympy as sp

from derivations import geometry, maclaurin
from derivations.finding import DISCREPANCY, is_zero
from derivations.symbols import paper_symbols
from pipeline.model.elastic_element import NSEE

S = paper_symbols()
d = S.R - S.r


def test_mac_from_replacements():
    # eq. (mac) = eq. (tns) with sin -> theta, cos -> 1 - theta^2/2, l_s d -> d^2
    alpha, beta = 2 * d**2 / (S.R * S.r), S.R * S.r
    printed = S.n * S.k_s * beta * S.theta**3 / (alpha + S.theta**2)
    assert is_zero(maclaurin.replacement_route(S) - printed)


def test_plain_maclaurin_series_of_tns():
    # eq. (tns)'s own series: n k_s beta theta^3/alpha (1 - (R^2 + R r + r^2)/(4 (R - r)^2) theta^2)
    # + O(theta^7); eq. (mac)'s has -theta^2/alpha in the bracket: they differ at theta^5.
    alpha = 2 * d**2 / (S.R * S.r)
    c = S.n * S.k_s * S.R * S.r / alpha
    exact = c * S.theta**3 * (1 - (S.R**2 + S.R * S.r + S.r**2) / (4 * d**2) * S.theta**2)
    mac = c * S.theta**3 * (1 - S.theta**2 / alpha)
    R_gt_r = {S.R: S.r + S.d}
    ser_exact = sp.series(geometry.printed_torque(S).subs(R_gt_r), S.theta, 0, 7).removeO()
    ser_mac = sp.series(maclaurin.printed_mac(S).subs(R_gt_r), S.theta, 0, 7).removeO()
    assert is_zero(ser_exact - exact.subs(R_gt_r))
    assert is_zero(ser_mac - mac.subs(R_gt_r))


def test_leading_relative_error():
    # (tau_mac - tau_ns)/tau_ns = (R^2 - R r + r^2)/(4 (R - r)^2) theta^2 + O(theta^4)
    expected = (S.R**2 - S.R * S.r + S.r**2) / (4 * d**2) * S.theta**2
    assert is_zero(maclaurin.leading_error(S).subs(S.d, d) - expected)


def test_verdict_is_an_erratum_with_the_theta5_coefficients(findings):
    # eq. (mac) is called a Maclaurin expansion: an erratum (misnomer), with both theta^5 coefficients
    f = findings["mac"]
    assert f.verdict == DISCREPANCY and f.kind == "misnomer"
    assert "n k_s R^2 r^2 (R^2 + R r + r^2)/(8 (R - r)^4) theta^5" in f.detail
    assert "n k_s R^3 r^3/(4 (R - r)^4) theta^5" in f.detail
    # the coefficients the erratum states, against SymPy's series, with R = r + d
    exact5, mac5 = (c.subs(S.R, S.r + S.d) for c in maclaurin.theta5_coefficients(S))
    R_gt_r = {S.R: S.r + S.d}
    assert is_zero(
        sp.series(geometry.printed_torque(S).subs(R_gt_r), S.theta, 0, 7).removeO().coeff(S.theta, 5) - exact5
    )
    assert is_zero(sp.series(maclaurin.printed_mac(S).subs(R_gt_r), S.theta, 0, 7).removeO().coeff(S.theta, 5) - mac5)
    # their ratio 2 R r / (R^2 + R r + r^2) < 1: R^2 - R r + r^2 > 0
    assert is_zero(sp.cancel(mac5 / exact5) - (2 * S.R * S.r / (S.R**2 + S.R * S.r + S.r**2)).subs(R_gt_r))


def test_design_range_error_matches_pipeline(paper):
    # 30-digit mpmath on the printed laws against the pipeline's float64 laws
    nsee = paper.nsee
    values = {S.n: nsee.n_springs, S.k_s: nsee.k_s, S.R: nsee.R, S.r: nsee.r}
    theta_d, rows, worst = maclaurin.design_range_errors(S, values, 15.0)
    assert float(nsee.torque(float(theta_d))) == pytest.approx(15.0, rel=1e-14)
    for theta, err in rows:
        t = float(theta)
        assert nsee.torque_maclaurin(t) / nsee.torque(t) - 1 == pytest.approx(float(err), rel=1e-10)
    grid = np.linspace(0, float(theta_d), 2001)[1:]
    assert float(worst[1]) == pytest.approx(np.max(nsee.torque_maclaurin(grid) / nsee.torque(grid) - 1), rel=1e-6)
    assert float(worst[0]) == pytest.approx(float(theta_d), rel=1e-15)  # the error grows over the whole range


def test_pipeline_maclaurin_law_is_eq_mac():
    sym = NSEE(S.n, S.k_s, S.R, S.r)
    assert is_zero(sym.torque_maclaurin(S.theta, xp=sp) - maclaurin.printed_mac(S))
    assert is_zero(sym.stiffness_maclaurin(S.theta, xp=sp) - sp.diff(maclaurin.printed_mac(S), S.theta))
