"""Compiled inner loops of the steady-state balances, for the NSEE's own laws.

The first-harmonic balance (pipeline.solvers.first_harmonic) inverts its DF and
the DF's slope thousands of times, and the multi-harmonic continuation
(pipeline.solvers.harmonic_balance) evaluates its AFT residual and Jacobian tens of
thousands of times, each on a few hundred samples: numpy's per-call cost,
not the arithmetic, set their speed. These loops do the same arithmetic
for the NSEE's exact law (eq. tns, eq. kns, via pipeline.solvers.simulation_kernel's laws)
and for its Maclaurin stiffness (the slope of eq. df); the numpy versions
stay the general ones, for any law, and the tests hold the two together.

numba compiles them once per machine, cached beside this file.

Shared parameters
-----------------
law : ndarray, shape (6,)
    pipeline.model.elastic_element.law_constants of the NSEE.
X : ndarray, shape (n, 2H)
    (a_1, b_1, a_3, b_3, ...) [rad] of n orbits, one per row.
E : ndarray, shape (samples, 2H)
    The basis [cos k tau_n, sin k tau_n] of the odd orders k on
    tau_n = 2 pi n / samples (pipeline.solvers.harmonic_balance.Problem.basis).
"""

import math

import numpy as np
from numba import njit

from pipeline.model.elastic_element import compiled_stiffness, compiled_torque


@njit(cache=True)
def aft_residual(x, omega, E, CS, orders, step, J, D, A_tau, forcing_index, law, R, R_x, R_w):
    """The multi-harmonic balance residual and its Jacobians, by AFT, for the exact law.

    pipeline.solvers.harmonic_balance.residual for the NSEE of eq. (tns): theta
    sampled on the basis E, tau_ns and k_ns (eq. kns) at every sample,
    R = L(omega) x + (2/N) E^T tau - A_tau e_forcing, R_x = L(omega) + P(k) with
    P the Galerkin projection of k (pipeline.solvers.harmonic_balance.
    stiffness_projection, from the cosine and sine sums C_m, S_m of k over
    the orders m the products of two orders make), R_w = L'(omega) x.

    Parameters
    ----------
    x : ndarray, shape (2H,)
        (a_k, b_k) per order k [rad].
    omega : float
        [rad/s].
    E : ndarray, shape (N, 2H)
        The basis [cos k tau_n, sin k tau_n] of the orders k.
    CS : ndarray, shape (N, 2M)
        cos(m tau_n), then sin(m tau_n), for m = 0, step, 2 step, ..
        (M of them), up to the largest j + k.
    orders : ndarray of int, shape (H,)
        The orders k: odd (j - k and j + k of two odd orders are even:
        step 2), or 0 .. H - 1 (step 1).
    step : int
        The spacing of CS's orders m.
    J, D, A_tau : float
        Inertia [kg m^2], damping [N m s/rad], torque amplitude [N m].
    forcing_index : int
        Where A_tau sin enters: 1 (b_1), or the sine coefficient of the
        input's order when omega is a subharmonic base frequency.
    R, R_w : ndarray, shape (2H,)
        Filled with the residual [N m] and dR/domega.
    R_x : ndarray, shape (2H, 2H)
        Filled with dR/dx.

    Returns
    -------
    None
        The results are in R, R_x and R_w.
    """
    samples, n = E.shape
    M = CS.shape[1] // 2
    C = np.zeros(M)
    S = np.zeros(M)
    F = np.zeros(n)
    for t in range(samples):
        theta = 0.0
        for i in range(n):
            theta += E[t, i] * x[i]
        tau = compiled_torque(theta, law)
        k = compiled_stiffness(theta, law)
        for i in range(n):
            F[i] += E[t, i] * tau
        for m in range(M):
            C[m] += CS[t, m] * k
            S[m] += CS[t, M + m] * k
    for m in range(M):
        C[m] /= samples
        S[m] /= samples
    assemble(x, omega, F, 2.0 / samples, C, S, orders, step, J, D, A_tau, forcing_index, R, R_x, R_w)


@njit(cache=True)
def assemble(x, omega, F, scale, C, S, orders, step, J, D, A_tau, forcing_index, R, R_x, R_w):
    """R, R_x and R_w of the balance (aft_residual) from the sums of the torque and the stiffness.

    Parameters
    ----------
    x : ndarray, shape (2H,)
        (a_k, b_k) per order k [rad].
    omega : float
        [rad/s].
    F : ndarray, shape (2H,)
        sum_n [cos k tau_n, sin k tau_n] tau_ns(theta_n) for each order k.
    scale : float
        2 / N.
    C, S : ndarray, shape (M,)
        (1/N) sum_n [cos, sin](m tau_n) k_ns(theta_n) for m = 0, step, 2 step, ...
    orders : ndarray of int, shape (H,)
        The orders k.
    step : int
        The spacing of the orders m of C and S.
    J, D, A_tau : float
        Inertia [kg m^2], damping [N m s/rad], torque amplitude [N m].
    forcing_index : int
        Where A_tau sin enters (aft_residual).
    R, R_w : ndarray, shape (2H,)
        Filled with the residual [N m] and dR/domega.
    R_x : ndarray, shape (2H, 2H)
        Filled with dR/dx.

    Returns
    -------
    None
        The results are in R, R_x and R_w.
    """
    H = x.size // 2
    for a in range(H):
        ka = orders[a]
        stiff, damp = -J * ka * ka * omega * omega, D * ka * omega
        R[2 * a] = stiff * x[2 * a] + damp * x[2 * a + 1] + scale * F[2 * a]
        R[2 * a + 1] = stiff * x[2 * a + 1] - damp * x[2 * a] + scale * F[2 * a + 1]
        R_w[2 * a] = -2 * J * ka * ka * omega * x[2 * a] + D * ka * x[2 * a + 1]
        R_w[2 * a + 1] = -2 * J * ka * ka * omega * x[2 * a + 1] - D * ka * x[2 * a]
        for b in range(H):
            kb = orders[b]
            d, s = abs(ka - kb) // step, (ka + kb) // step  # stored at m / step
            sign = 1.0 if ka > kb else (-1.0 if ka < kb else 0.0)
            R_x[2 * a, 2 * b] = C[d] + C[s]
            R_x[2 * a, 2 * b + 1] = S[s] - sign * S[d]
            R_x[2 * a + 1, 2 * b] = S[s] + sign * S[d]
            R_x[2 * a + 1, 2 * b + 1] = C[d] - C[s]
        R_x[2 * a, 2 * a] += stiff
        R_x[2 * a + 1, 2 * a + 1] += stiff
        R_x[2 * a, 2 * a + 1] += damp
        R_x[2 * a + 1, 2 * a] -= damp
    R[forcing_index] -= A_tau


@njit(cache=True)
def arclength_correct(
    y_pred, t, x_ref, omega_ref, E, CS, orders, step, J, D, A_tau, forcing_index, law, hold_b0, tol, max_iter, F, G
):
    """pipeline.solvers.arclength.correct on the compiled balance (aft_residual), in the scaled unknowns of pipeline.solvers.branch_continuation.Arc.

    Newton from y_pred on R(y) / A_tau = 0 bordered with t . (y - y_pred) = 0,
    y = (x / x_ref, omega / omega_ref): the same steps as the Python
    corrector on Arc.jacobian (the same products and quotients, numpy's
    norm as sqrt(dot), the bordered system by LAPACK's gesv), without
    numpy's cost per call on each iteration's small arrays.

    Parameters
    ----------
    y_pred, t : ndarray, shape (2H + 1,)
        The predictor and the tangent the step was taken along.
    x_ref, omega_ref : float
        The scales of the coefficients [rad] and of omega [rad/s].
    E, CS, orders, step, J, D, A_tau, forcing_index, law
        As aft_residual.
    hold_b0 : bool
        b_0's row is b_0 = 0 (pipeline.solvers.harmonic_balance._hold_b0): every
        order, not the odd ones only.
    tol : float
        Norm of the bordered residual that counts as converged.
    max_iter : int
        Newton iterations at most.
    F, G : ndarray, shapes (2H,) and (2H, 2H + 1)
        Filled with the scaled residual and its Jacobian at the last
        iterate evaluated (Arc.jacobian's, at the converged point).

    Returns
    -------
    (ndarray, int, int)
        The last iterate, the iterations taken, and the outcome: 0
        converged, 1 a non-finite residual, 2 no convergence in max_iter
        (pipeline.solvers.arclength.correct returns None for 1, 2 and a singular
        system, which gesv raises as LinAlgError).
    """
    n = y_pred.size - 1
    y = y_pred.copy()
    x = np.empty(n)
    R, R_x, R_w = np.empty(n), np.empty((n, n)), np.empty(n)
    bordered, rhs = np.empty((n + 1, n + 1)), np.empty(n + 1)
    for it in range(1, max_iter + 1):
        for i in range(n):
            x[i] = y[i] * x_ref
        aft_residual(x, y[n] * omega_ref, E, CS, orders, step, J, D, A_tau, forcing_index, law, R, R_x, R_w)
        if hold_b0:
            R[1], R_w[1] = x[1], 0.0
            R_x[1, :] = 0.0
            R_x[1, 1] = 1.0
        for i in range(n):
            F[i] = R[i] / A_tau
            for j in range(n):
                G[i, j] = R_x[i, j] * x_ref / A_tau
            G[i, n] = R_w[i] * omega_ref / A_tau
        rhs[:n] = F
        rhs[n] = np.dot(t, y - y_pred)
        if not np.all(np.isfinite(rhs)):
            return y, it, 1
        if np.sqrt(np.dot(rhs, rhs)) <= tol:
            return y, it, 0
        bordered[:n, :] = G
        bordered[n, :] = t
        y = y - np.linalg.solve(bordered, rhs)
    return y, max_iter, 2


@njit(cache=True)
def exact_law_samples(theta, law, stiffness, out):
    """tau_ns (eq. tns) or k_ns (eq. kns) at every element of theta.

    Parameters
    ----------
    theta : ndarray, C-contiguous
        Deflections [rad].
    stiffness : bool
        k_ns [N m/rad] if true, else tau_ns [N m].
    out : ndarray, C-contiguous, the shape of theta
        Filled with the law's values.

    Returns
    -------
    None
        The values are in ``out``.
    """
    flat, res = theta.ravel(), out.ravel()
    for i in range(flat.size):
        res[i] = compiled_stiffness(flat[i], law) if stiffness else compiled_torque(flat[i], law)


@njit(cache=True)
def trig_peak(X, theta, orders, out):
    """max |theta(t)| of each row's trigonometric polynomial (pipeline.solvers.orbit_measures.deflection_amplitude).

    The largest of the samples theta, then four Newton steps on
    theta'(tau) = 0 from it, each kept within half a sample spacing.

    Parameters
    ----------
    X : ndarray, shape (n, 2H)
        The coefficients (a_k, b_k) of each row.
    theta : ndarray, shape (n, samples)
        Each row's theta at tau_t = 2 pi t / samples.
    orders : ndarray, shape (H,)
        The harmonic order of each coefficient pair, as floats.
    out : ndarray, shape (n,)
        Filled with max |theta| [rad].

    Returns
    -------
    None
        The peaks are in ``out``.
    """
    samples = theta.shape[1]
    H = X.shape[1] // 2
    half_step = np.pi / samples
    for r in range(X.shape[0]):
        best, at = -1.0, 0
        for t in range(samples):
            if abs(theta[r, t]) > best:
                best, at = abs(theta[r, t]), t
        tau = 2 * np.pi * at / samples
        for _ in range(4):
            d1, d2 = 0.0, 0.0
            for j in range(H):
                k = orders[j]
                c, s = math.cos(k * tau), math.sin(k * tau)
                a, b = X[r, 2 * j], X[r, 2 * j + 1]
                d1 += k * (b * c - a * s)
                d2 -= k * k * (a * c + b * s)
            step = d1 / d2 if d2 != 0 else 0.0
            tau -= min(max(step, -half_step), half_step)
        peak = 0.0
        for j in range(H):
            k = orders[j]
            peak += X[r, 2 * j] * math.cos(k * tau) + X[r, 2 * j + 1] * math.sin(k * tau)
        out[r] = max(abs(peak), best)


@njit(cache=True)
def variational_rhs(t, y, A_tau, omega, J, D, law):
    """The exact model and its variational equation (pipeline.solvers.shooting.monodromy), for the NSEE's law.

    J theta'' + D theta' + tau_ns(theta) = A_tau sin(omega t) (eq. tns) and
    J P'' + D P' + k_ns(theta) P = 0 (eq. kns) for the 2 x 2 fundamental
    matrix P, as the first-order system of y = (theta, theta', P11, P12,
    P21, P22) (P21, P22 the rates of P11, P12).

    Parameters
    ----------
    t : float
        Time [s].
    y : ndarray, shape (6,)
        The state.
    A_tau, omega : float
        Input amplitude [N m] and frequency [rad/s].
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].

    Returns
    -------
    ndarray, shape (6,)
        dy/dt.
    """
    theta, v = y[0], y[1]
    k = compiled_stiffness(theta, law)
    out = np.empty(6)
    out[0] = v
    out[1] = (A_tau * math.sin(omega * t) - D * v - compiled_torque(theta, law)) / J
    out[2], out[3] = y[4], y[5]
    out[4] = -(k * y[2] + D * y[4]) / J
    out[5] = -(k * y[3] + D * y[5]) / J
    return out
