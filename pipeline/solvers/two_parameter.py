"""Two-parameter continuation of the multi-harmonic balance: folds and 0 dB points.

Beyond the paper. The balance R(x, omega, A_tau) = 0 of
pipeline.solvers.harmonic_balance has, at each torque amplitude, its folds and its 0 dB
point; across the (A_tau, omega) plane each traces a curve, followed here by
pseudo-arclength continuation (``trace``) of an extended system:

- a fold (saddle-node), where R_x has a null vector v (``FoldSystem``):
  R = 0, R_x v = 0, |v| = 1, in (x, v, omega, A_tau). Its Jacobian is
  exact: d(R_x v)/dx is the Galerkin projection of k_ns'(theta(t)) (E v)(t)
  (multiharmonic.stiffness_projection), k_ns' by a complex step of eq.
  (kns) (the law is analytic), d(R_x v)/domega = L'(omega) v, and
  dR/dA_tau = -e_b1. Started at the resonance's jump-down fold, the curve
  runs down in A_tau to the cusp, where the two folds meet (A_tau turns)
  and hysteresis begins, and back up as the jump-up fold.
- the 0 dB point (``ZeroDbSystem``): R = 0 and RMS(tau_ns(theta)) =
  A_tau / sqrt 2 (the steady-state gain of Sec. IV is 1), in
  (x, omega, A_tau).

Unknowns are scaled (x by x_ref, omega by omega_ref, A_tau by its start).

Shared parameters
-----------------
problem : pipeline.solvers.harmonic_balance.Problem
    The balance at the curve's harmonic count H; its A_tau is the start's.
"""

from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from pipeline.solvers import arclength, harmonic_balance

COMPLEX_STEP = 1e-30  # [rad]: k_ns'(theta) = Im k_ns(theta + i h) / h, exact to rounding
NEWTON_TOL = 1e-11  # scaled residual of an extended system
NEWTON_MAX_ITER = 10
STEP_INITIAL, STEP_MIN, STEP_MAX = 1e-3, 1e-6, 2e-2  # arclength, scaled units
MAX_POINTS = 4000
TURN_STOP = 1e-14  # Brent tolerance on the step to a turning point in A_tau
# How a traced curve ends.
END_STATUSES = {
    "range_end": "it left the range of torque amplitudes or frequencies asked for",
    "stalled": "the continuation stalled (its step fell below the minimum)",
    "points": "it reached MAX_POINTS",
}


def _stiffness_slope(nsee, theta):
    """k_ns'(theta) [N m/rad^2] by a complex step of the closed form of eq. (kns)."""
    return np.imag(nsee.stiffness(theta + 1j * COMPLEX_STEP)) / COMPLEX_STEP


class FoldSystem:
    """R = 0, R_x v = 0, |v| = 1 on scaled y = (x / x_ref, v, omega / omega_ref, A_tau / A_ref)."""

    def __init__(self, problem):
        self.p, self.n, self.A_ref = problem, 2 * problem.harmonics, problem.A_tau

    def start(self, x, omega):
        """The scaled point of a fold at (x, omega), its null vector from the SVD of R_x."""
        v = np.linalg.svd(harmonic_balance.residual(self.p, x, omega)[1])[2][-1]
        return np.concatenate([x / self.p.x_ref, v, [omega / self.p.omega_ref, 1.0]])

    def point(self, y):
        """(x [rad], omega [rad/s], A_tau [N m]) of the scaled point y."""
        n, p = self.n, self.p
        return y[:n] * p.x_ref, y[2 * n] * p.omega_ref, y[2 * n + 1] * self.A_ref

    def __call__(self, y):
        """(F, G): the residual (4H + 1,) and its Jacobian by y (4H + 1, 4H + 2)."""
        n, p = self.n, self.p
        x, omega, A_tau = self.point(y)
        v = y[n : 2 * n]
        R, R_x, R_w = harmonic_balance.residual(replace(p, A_tau=A_tau), x, omega)
        E = p.basis(p.samples)
        R_xx_v = harmonic_balance.stiffness_projection(_stiffness_slope(p.nsee, E @ x) * (E @ v), p.orders)
        dL = harmonic_balance.linear_part(p, omega)[1]
        row = p.x_ref / self.A_ref  # R_x v in units of A_tau / x_ref
        F = np.concatenate([R / self.A_ref, R_x @ v * row, [0.5 * (v @ v - 1)]])
        G = np.zeros((2 * n + 1, 2 * n + 2))
        G[:n, :n] = R_x * p.x_ref / self.A_ref
        G[:n, 2 * n] = R_w * p.omega_ref / self.A_ref
        G[1, 2 * n + 1] = -1.0  # dR/dA_tau = -e_b1
        G[n : 2 * n, :n] = R_xx_v * p.x_ref * row
        G[n : 2 * n, n : 2 * n] = R_x * row
        G[n : 2 * n, 2 * n] = dL @ v * p.omega_ref * row
        G[2 * n, n : 2 * n] = v
        return F, G


class ZeroDbSystem:
    """R = 0, RMS(tau_ns) = A_tau / sqrt 2 on scaled y = (x / x_ref, omega / omega_ref, A_tau / A_ref)."""

    def __init__(self, problem):
        self.p, self.n, self.A_ref = problem, 2 * problem.harmonics, problem.A_tau
        self.E = problem.basis(harmonic_balance.CHECK_OVERSAMPLING * problem.samples)  # gain_rms's samples

    def point(self, y):
        """(x [rad], omega [rad/s], A_tau [N m]) of the scaled point y."""
        n, p = self.n, self.p
        return y[:n] * p.x_ref, y[n] * p.omega_ref, y[n + 1] * self.A_ref

    def __call__(self, y):
        """(F, G): the residual (2H + 1,) and its Jacobian by y (2H + 1, 2H + 2)."""
        n, p = self.n, self.p
        x, omega, A_tau = self.point(y)
        R, R_x, R_w = harmonic_balance.residual(replace(p, A_tau=A_tau), x, omega)
        theta = self.E @ x
        tau = harmonic_balance.law_samples(p.nsee, theta)
        rms = np.sqrt(np.mean(tau**2))
        d_rms = (tau * harmonic_balance.law_samples(p.nsee, theta, stiffness=True)) @ self.E / (tau.size * rms)
        F = np.concatenate([R, [rms - A_tau / np.sqrt(2)]]) / self.A_ref
        G = np.zeros((n + 1, n + 2))
        G[:n, :n], G[:n, n], G[1, n + 1] = R_x * p.x_ref / self.A_ref, R_w * p.omega_ref / self.A_ref, -1.0
        G[n, :n], G[n, n + 1] = d_rms * p.x_ref / self.A_ref, -1 / np.sqrt(2)
        return F, G


def _correct(system, y_pred, t):
    return arclength.correct(system, y_pred, t, NEWTON_TOL, NEWTON_MAX_ITER)


def _tangent(system, y, previous):
    return arclength.tangent(system, y, previous)


def polish(system, y):
    """y corrected at its own A_tau (the last unknown held).

    Returns
    -------
    ndarray or None
        The scaled point, or None where Newton does not converge.
    """
    return _correct(system, y, np.eye(y.size)[-1])[0]


def trace(system, y, direction, A_tau_range, omega_range):
    """Pseudo-arclength continuation of system(y) = 0 from y, A_tau first moving by ``direction``.

    Where A_tau turns (a cusp of a fold curve) the turning point is located
    by Brent's method along the arc and inserted.

    Parameters
    ----------
    system : FoldSystem or ZeroDbSystem
    y : ndarray
        A scaled point of the curve.
    direction : float
        The sign of A_tau's change at the start.
    A_tau_range, omega_range : (float, float)
        The torque amplitudes [N m] and frequencies [rad/s] to stay within.

    Returns
    -------
    (list of ndarray, list of int, str)
        The scaled points in order, the indices of A_tau's turning points
        among them, and the status (a key of END_STATUSES).
    """
    start = np.zeros(y.size)
    start[-1] = direction
    t = _tangent(system, y, start)
    points, turns, step = [y], [], STEP_INITIAL
    while len(points) < MAX_POINTS:
        y_new, its = _correct(system, y + step * t, t)
        t_new = None if y_new is None else _tangent(system, y_new, t)
        if y_new is None or (t_new @ t < 0.9 and step > STEP_MIN):
            step /= 2
            if step < STEP_MIN:
                return points, turns, "stalled"
            continue
        if np.sign(t_new[-1]) != np.sign(t[-1]):
            turn = _turning_point(system, y, t, step)
            if turn is not None:
                turns.append(len(points))
                points.append(turn)
        y, t = y_new, t_new
        points.append(y)
        _, w, a = system.point(y)
        if not (A_tau_range[0] <= a <= A_tau_range[1] and omega_range[0] <= w <= omega_range[1]):
            return points, turns, "range_end"
        step = min(step * (1.5 if its <= 3 else 1.0), STEP_MAX)
    return points, turns, "points"


def _turning_point(system, y, t, step):
    """The point between y and y + step t where the tangent's A_tau component is 0, or None."""

    def t_A(s):
        y_s, _ = _correct(system, y + s * t, t)
        return np.nan if y_s is None else _tangent(system, y_s, t)[-1]

    try:
        s = brentq(t_A, 0.0, step, xtol=TURN_STOP)
    except ValueError:
        return None
    return _correct(system, y + s * t, t)[0]
