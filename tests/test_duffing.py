"""Beyond the paper: our harmonic balance and continuation on a Duffing oscillator,
against an implementation nobody here wrote (issue 16).

The oracle is algebraic-hbm (H. Daenschel and L. Lentz, "An Algebraic
Representation of the Harmonic Balance Method for Ordinary Differential
Equations with Polynomial Coefficients"; PyPI ``algebraic-hbm``, a test-only
dependency): it expands the Galerkin residual of a polynomial ODE exactly,
all harmonics 0 .. n and the mean included, where ours (pipeline.
multiharmonic) samples the law in time (AFT) on the odd harmonics only.
For a cubic law the AFT's 16 H samples per period alias nothing (the
residual's highest harmonic is 3 (2H - 1) < 16 H - (2H - 1)), so the two
must agree to rounding, folds and coexisting orbits included.

    J x'' + D x' + k x + eps x^3 = A sin(omega t)
"""

import algebraic_hbm  # a declared test dependency: missing, the suite fails rather than skips
import numpy as np
import pytest

from pipeline.model.elastic_element import TorqueLaw
from pipeline.solvers import branch_continuation, harmonic_balance

J, D, K, EPS, A = 1.0, 0.1, 1.0, 0.5, 0.3  # hardening: a resonance bent to the right, with folds
H = 5  # odd harmonics 1 .. 9 of ours; orders 0 .. 9 of theirs


class Duffing:
    """k x + eps x^3 as a law pipeline.solvers.harmonic_balance can continue (an NSEE's interface)."""

    peak_deflection = 1e3  # no torque peak: the continuation is never cut
    max_stiffness = K + 3 * EPS * 4.0**2  # at |x| = 4, above this branch's largest orbit

    def torque(self, x):
        return K * x + EPS * x**3

    def stiffness(self, x):
        return K + 3 * EPS * x**2

    def law(self, name):
        return TorqueLaw(name, self.torque, self.stiffness, self.peak_deflection)


def _theirs(eps, forcing):
    """algebraic-hbm's residual F(c, omega) and Jacobian dF/dc at order 2H - 1: eps x^3, forcing ``forcing`` sin(omega t) in its convention."""
    ode = algebraic_hbm.ODE_2nd_Order_Poly_Coeffs(
        mass=J, damping=D, stiffness=K, monomials={3: eps}, excitation=(0.0, 0.0, forcing)
    )
    hbm = algebraic_hbm.Algebraic_HBM(ODE=ode, order=2 * H - 1)
    hbm.generate_multivariate_polynomials()
    F, DF = hbm.compile()
    return F, DF[0]


@pytest.fixture(scope="module")
def oracle():
    # their forcing's sign, pinned on the linear oscillator, whose response
    # x = Im(A e^{i w t} / (k - J w^2 + i D w)) is known exactly
    w = 1.2
    G = A / (K - J * w**2 + 1j * D * w)
    linear = np.zeros(4 * H - 1)
    linear[1], linear[2] = G.imag, G.real  # c_1 cos + c_2 sin
    for sign in (1.0, -1.0):
        if np.abs(_theirs(0.0, sign * A)[0](linear, w)).max() < 1e-12:
            return _theirs(EPS, sign * A)
    pytest.fail("algebraic-hbm's forcing is neither +A nor -A sin(omega t) on the linear oscillator")


def _to_theirs(x):
    """(a_1, b_1, a_3, b_3, ...) of ours -> (c_0, cos 1, sin 1, cos 2, sin 2, ...) of theirs."""
    c = np.zeros(4 * H - 1)
    for j in range(H):
        k = 2 * j + 1
        c[2 * k - 1], c[2 * k] = x[2 * j], x[2 * j + 1]
    return c


@pytest.fixture(scope="module")
def branch():
    # our continuation over 0.3 .. 3 rad/s, then every point re-solved at H = 5
    b = branch_continuation.branch(Duffing(), J, D, A, 0.3, 3.0)
    p = harmonic_balance.Problem(Duffing(), J, D, A, H, b.problem.x_ref, b.problem.omega_ref)
    pad = np.zeros((b.omega.size, max(0, 2 * H - b.coefficients.shape[1])))
    X = np.hstack([b.coefficients, pad])[:, : 2 * H]
    return b, np.array([harmonic_balance.solve_fixed_frequency(p, x, w) for x, w in zip(X, b.omega)])


def test_every_continued_orbit_solves_their_balance(oracle, branch):
    F, _ = oracle
    b, X = branch
    assert len(b.folds) == 2, [f["kind"] for f in b.folds]  # the hardening resonance's two folds
    for x, w in zip(X[::37], b.omega[::37]):
        c = _to_theirs(x)
        assert np.abs(F(c, w)).max() <= 1e-11 * A, w


def test_their_newton_returns_to_our_orbits_and_finds_no_other(oracle, branch):
    # from each of our orbits, perturbed by 1 %, their Newton converges back to it;
    # inside the hysteresis band, the three coexisting orbits are three such roots
    F, dF = oracle
    b, X = branch
    rng = np.random.default_rng(0)
    lo, hi = sorted(f["omega"] for f in b.folds)
    w = 0.5 * (lo + hi)
    crossings = np.flatnonzero(np.sign(b.omega[:-1] - w) != np.sign(b.omega[1:] - w))
    assert crossings.size == 3, crossings  # three orbits at one frequency
    for i in np.concatenate([crossings, np.arange(0, b.omega.size, 97)]):
        target = _to_theirs(X[i])
        c = target * (1 + 0.01 * rng.standard_normal(target.size))
        for _ in range(20):
            step = np.linalg.solve(dF(c, b.omega[i]), F(c, b.omega[i]))
            c = c - step
            if np.abs(step).max() <= 1e-14 * np.abs(c).max():
                break
        np.testing.assert_allclose(c, target, rtol=0, atol=1e-10 * np.abs(target).max())
