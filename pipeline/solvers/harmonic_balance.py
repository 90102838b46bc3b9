"""Multi-harmonic balance of the exact physical model, with Floquet stability.

Beyond the paper: the reference the one-harmonic DF balance
(pipeline.solvers.first_harmonic) is judged against. The T-periodic steady state of

    J theta'' + D theta' + tau_ns(theta) = A_tau sin(omega t)

(eq. tns, Fig. phs) is sought as theta = sum_k a_k cos(k omega t) +
b_k sin(k omega t) over the odd harmonics k = 1, 3, ..., 2H - 1: an odd law
and an odd forcing keep the primary response half-wave symmetric,
theta(t + T/2) = -theta(t), which kills the even harmonics and the mean.
Alternating frequency-time (AFT): theta is sampled at SAMPLES_PER_ORDER
samples per harmonic order, tau_ns is evaluated in time and projected back.
The balance residual per harmonic is

    cos: -J k^2 omega^2 a_k + D k omega b_k + F_k^c,
    sin: -J k^2 omega^2 b_k - D k omega a_k + F_k^s - A_tau [k = 1],

with F the Fourier coefficients of tau_ns(theta(t)) and an exact Jacobian
(the projection of k_ns(theta(t)), eq. kns). H is raised until the largest
omitted odd harmonic of tau_ns(theta(t)) is below HB_RTOL A_tau at every
point of the branch: the truncated series then satisfies the full equation
to that residual.

The branch is continued in omega by pseudo-arclength (tangent predictor,
Newton corrector on the residual plus the arclength condition, on scaled
variables), which passes the folds; a fold is located where the tangent's
omega component changes sign, refined by Brent's method along the arc.

The continuation starts at the bottom of the frequency range, on the
branch connected to omega -> 0. Where that start does not converge, or the
continuation stops short of the top (it stalls, turns back, or the orbit's
deflection reaches the NSEE's torque peak, past which the static range
ends), or reaches the top on another orbit than the one connected to
omega -> inf there (the resonant branch, its fold above the range), a
second piece starts at the top, on the branch connected to omega -> inf,
and runs down. Each piece records how it ended (``ends``), so
a branch that is cut or not found is a recorded outcome, not an error.

Stability: the Floquet multipliers of the periodic orbit, from the
monodromy matrix of the variational (Hill) equation
J d'' + D d' + k_ns(theta(t)) d = 0 over one period, integrated by RK4 on
the same step rule as pipeline.solvers.simulate. Their product is exp(-D T / J)
(Liouville); the orbit is stable when both lie inside the unit circle.

Shared parameters
-----------------
problem : Problem
    The balance: the NSEE, J, D, A_tau and the harmonic count H.
x : ndarray, shape (2H,)
    One orbit's coefficients (a_1, b_1, a_3, b_3, ...) [rad].
X : ndarray, shape (n, 2H)
    n orbits' coefficients, one per row.
omega : float or ndarray, shape (n,)
    Input frequency [rad/s] (of each orbit).
"""

from dataclasses import dataclass, replace
from functools import lru_cache

import numba
import numpy as np
from scipy.optimize import brentq

from pipeline.model.describing_function import amplitude_from_torque
from pipeline.solvers import arclength, balance_kernel, first_harmonic, simulation_kernel
from pipeline.solvers.simulate import fastest_natural_frequency, steps_per_period

HB_RTOL = 1e-6  # omitted harmonics of tau_hb, relative to A_tau
RESIDUAL_TOL = 1e-9  # a stored orbit's balance residual over A_tau
MIN_HARMONICS = 3  # H: odd harmonics 1, 3, 5 at least
MAX_HARMONICS = 64
FFT_HARMONICS = 64  # from this H up, the compiled residual sums by FFT: fewer operations than the direct sums from about here (make bench)
SAMPLES_PER_ORDER = 8  # AFT time samples per harmonic order (2H of them per odd harmonic)
CHECK_OVERSAMPLING = 4  # samples for the omitted-harmonic check, relative to the AFT's
# H falls by one only where the harmonic it would leave omitted is below this
# times HB_RTOL / 100 (_Continuation.adapt): the orbit at H - 1 has that omitted
# harmonic close to, not exactly at, its value at H, and the margin covers the gap.
DROP_MARGIN = 1.25
NEWTON_TOL = 1e-12  # corrector: scaled residual norm
NEWTON_MAX_ITER = 12
STEP_INITIAL, STEP_MIN, STEP_MAX = 1e-3, 1e-7, 2e-2  # arclength steps, scaled units
FOLD_STOP = 1e-15  # Brent tolerance on the arclength step to a fold


@dataclass(frozen=True)
class Problem:
    """One forced response: the model, the amplitude and the truncation.

    ``x_ref`` [rad] and ``omega_ref`` [rad/s] scale the unknowns for the
    arclength: the static deflection at A_tau and the top of the range.
    """

    nsee: object
    J: float
    D: float
    A_tau: float
    harmonics: int
    x_ref: float
    omega_ref: float
    forcing_order: int = 1  # the input at this harmonic of omega: 3 for a 1:3 subharmonic orbit
    symmetric: bool = True  # half-wave symmetric: the odd orders only; False: every order, the mean included

    @property
    def forcing_index(self):
        """Index of the input's sine coefficient among the coefficients (a_k, b_k per order k)."""
        return 2 * ((self.forcing_order - 1) // 2) + 1 if self.symmetric else 2 * self.forcing_order + 1

    @property
    def orders(self):
        """The harmonic orders of the coefficient pairs: 1, 3, ..., 2H - 1, or 0, 1, ..., H - 1.

        Without half-wave symmetry the first pair is (a_0, b_0): a_0 the
        mean, and b_0 (the sine of order 0) held at zero by its equation.
        """
        return _orders(self.harmonics, self.symmetric)

    def basis(self, samples):
        """E (samples x 2H): [cos k tau_n, sin k tau_n] on tau_n = 2 pi n / samples.

        Parameters
        ----------
        samples : int

        Returns
        -------
        ndarray, shape (samples, 2H)
        """
        return _basis(self.harmonics, samples, self.symmetric)

    @property
    def samples(self):
        return SAMPLES_PER_ORDER * 2 * self.harmonics


@lru_cache(maxsize=256)
def _orders(harmonics, symmetric):
    out = np.arange(1, 2 * harmonics, 2) if symmetric else np.arange(harmonics)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=256)
def _basis(harmonics, samples, symmetric=True):
    tau = 2 * np.pi * np.arange(samples) / samples
    kt = tau[:, None] * _orders(harmonics, symmetric)[None, :]
    E = np.empty((samples, 2 * harmonics))
    E[:, 0::2], E[:, 1::2] = np.cos(kt), np.sin(kt)
    E.setflags(write=False)
    return E


def linear_part(problem, omega):
    """Blocks of the linear dynamics -J k^2 omega^2, +-D k omega, and their omega-derivative.

    Returns
    -------
    (ndarray, ndarray)
        L(omega) and dL/domega, each (2H, 2H) [N m/rad], [N m s/rad].
    """
    k = problem.orders.astype(float)
    n = 2 * problem.harmonics
    L, dL = np.zeros((n, n)), np.zeros((n, n))
    c = np.arange(0, n, 2)
    L[c, c] = L[c + 1, c + 1] = -problem.J * k**2 * omega**2
    L[c, c + 1] = problem.D * k * omega
    L[c + 1, c] = -problem.D * k * omega
    dL[c, c] = dL[c + 1, c + 1] = -2 * problem.J * k**2 * omega
    dL[c, c + 1] = problem.D * k
    dL[c + 1, c] = -problem.D * k
    return L, dL


def residual(problem, x, omega):
    """Balance residual [N m] (2H,) and its Jacobians in x and omega.

    Compiled for the NSEE of eq. (tns) (pipeline.solvers.balance_kernel.
    aft_residual), over odd orders or every one; numpy's AFT
    (``residual_numpy``) for any other law.

    Returns
    -------
    (ndarray, ndarray, ndarray)
        R (2H,) [N m], dR/dx (2H, 2H) and dR/domega (2H,).
    """
    law = balance_kernel.compiled_law(problem.nsee)
    if law is None:
        return residual_numpy(problem, x, omega)
    n = 2 * problem.harmonics
    R, R_x, R_w = np.empty(n), np.empty((n, n)), np.empty(n)
    x = np.ascontiguousarray(x, dtype=float)
    step = 2 if problem.symmetric else 1
    if problem.harmonics < FFT_HARMONICS:
        E, CS = _aft_tables(problem.harmonics, problem.samples, problem.symmetric)
        balance_kernel.aft_residual(
            x,
            float(omega),
            E,
            CS,
            problem.orders,
            step,
            problem.J,
            problem.D,
            problem.A_tau,
            problem.forcing_index,
            law,
            R,
            R_x,
            R_w,
        )
    else:  # the same sums by FFT: O(N log N) instead of O(N H)
        theta = time_samples(problem, x, problem.samples)[0]
        tau, k = law_samples(problem.nsee, theta), law_samples(problem.nsee, theta, stiffness=True)
        (Ct, St), (C, S) = cosine_sine_means(tau), cosine_sine_means(k)
        F = np.empty(n)  # the kernel's unnormalised sums of tau
        F[0::2], F[1::2] = Ct[problem.orders] * problem.samples, St[problem.orders] * problem.samples
        m = np.arange(0, 2 * problem.orders[-1] + 1, step)
        balance_kernel.assemble(
            x,
            float(omega),
            F,
            2.0 / problem.samples,
            np.ascontiguousarray(C[m]),
            np.ascontiguousarray(S[m]),
            problem.orders,
            step,
            problem.J,
            problem.D,
            problem.A_tau,
            problem.forcing_index,
            R,
            R_x,
            R_w,
        )
    if not problem.symmetric:
        _hold_b0(x, R, R_x, R_w)
    return R, R_x, R_w


def _hold_b0(x, R, R_x, R_w):
    """b_0's row of the balance over every order: b_0 = 0 (its basis column, sin 0, is zero)."""
    R[1], R_x[1], R_x[1, 1], R_w[1] = x[1], 0.0, 1.0, 0.0


def residual_numpy(problem, x, omega):
    """``residual`` by numpy, for any law ``problem.nsee`` has and every order: the general AFT.

    Without half-wave symmetry the mean's row is 2 mean(tau_ns) (the
    projection's factor 2/N on every row), and b_0's row is b_0 itself.

    Returns
    -------
    (ndarray, ndarray, ndarray)
        R (2H,) [N m], dR/dx (2H, 2H) and dR/domega (2H,).
    """
    E = problem.basis(problem.samples)
    theta = E @ x
    scale = 2.0 / E.shape[0]
    L, dL = linear_part(problem, omega)
    R = L @ x + scale * (E.T @ problem.nsee.torque(theta))
    R[problem.forcing_index] -= problem.A_tau
    R_x = L + stiffness_projection(problem.nsee.stiffness(theta), problem.orders)
    R_w = dL @ x
    if not problem.symmetric:
        _hold_b0(x, R, R_x, R_w)
    return R, R_x, R_w


@lru_cache(maxsize=256)
def _aft_tables(harmonics, samples, symmetric=True):
    """The basis E and the table [cos m tau_n, sin m tau_n] of the compiled AFT: m = 0, 2, .. 4H - 2 (odd orders), or 0, 1, .. 2H - 2."""
    tau = 2 * np.pi * np.arange(samples) / samples
    m = np.arange(0, 4 * harmonics - 1, 2) if symmetric else np.arange(2 * harmonics - 1)
    mt = tau[:, None] * m[None, :]
    CS = np.ascontiguousarray(np.hstack([np.cos(mt), np.sin(mt)]))
    return _basis(harmonics, samples, symmetric), CS


def law_samples(nsee, theta, stiffness=False):
    """tau_ns(theta) [N m] (eq. tns), or k_ns(theta) [N m/rad] (eq. kns), of ``nsee``'s law.

    Compiled for the NSEE (pipeline.solvers.balance_kernel.exact_law_samples).

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE, or any object with its ``torque`` and ``stiffness``
    theta : ndarray
        Deflections [rad].
    stiffness : bool
        k_ns instead of tau_ns.

    Returns
    -------
    ndarray
        The shape of ``theta``.
    """
    law = balance_kernel.compiled_law(nsee)
    if law is None:
        return nsee.stiffness(theta) if stiffness else nsee.torque(theta)
    theta = np.ascontiguousarray(theta, dtype=float)
    out = np.empty(theta.shape)
    balance_kernel.exact_law_samples(theta, law, stiffness, out)
    return out


@lru_cache(maxsize=256)
def _projection_indices(harmonics, symmetric):
    """|j - k| and j + k for the orders j (rows), k (columns), and the sign of j - k."""
    k = _orders(harmonics, symmetric)
    diff = k[:, None] - k[None, :]
    return np.abs(diff), k[:, None] + k[None, :], np.sign(diff)


def cosine_sine_means(samples):
    """(C_m, S_m) = (1/N) sum_n f_n (cos, sin)(m tau_n) for m = 0 .. N/2, from one real FFT.

    Parameters
    ----------
    samples : ndarray, shape (N,)
        f_n on the N equispaced phases tau_n = 2 pi n / N.

    Returns
    -------
    (ndarray, ndarray)
        C and S, each shape (N // 2 + 1,).
    """
    X = np.fft.rfft(samples) / samples.size
    return X.real, -X.imag


def stiffness_projection(k_samples, orders):
    """(2/N) E^T diag(k) E, the Galerkin projection of a stiffness k(tau_n), from one FFT.

    With C_m - i S_m = (1/N) sum_n k_n exp(-i m tau_n), products of cosines
    and sines give, for orders j (rows) and k (columns):
    cos-cos C_{j-k} + C_{j+k}, cos-sin S_{j+k} - S_{j-k}, sin-cos
    S_{j+k} + S_{j-k}, sin-sin C_{j-k} - C_{j+k} (S_{-m} = -S_m). It
    equals the matrix product to rounding (tests/test_nfr.py) at O(H^2)
    cost instead of O(N H^2).

    Parameters
    ----------
    k_samples : ndarray, shape (N,)
        k(tau_n) [N m/rad] on N equispaced phases, N > 2 max(orders).
    orders : ndarray of int, shape (H,)
        The problem's orders (Problem.orders): odd, or 0, 1, ..., H - 1.

    Returns
    -------
    ndarray, shape (2H, 2H)
    """
    C, S = cosine_sine_means(k_samples)
    harmonics, symmetric = orders.size, bool(orders[0] == 1)
    d, s, sign = _projection_indices(harmonics, symmetric)
    out = np.empty((2 * harmonics, 2 * harmonics))
    out[0::2, 0::2] = C[d] + C[s]
    out[0::2, 1::2] = S[s] - sign * S[d]
    out[1::2, 0::2] = S[s] + sign * S[d]
    out[1::2, 1::2] = C[d] - C[s]
    return out


def omitted_harmonic(problem, x):
    """Largest harmonic of tau_ns(theta(t)) above the problem's orders, over A_tau.

    The odd ones above 2H - 1 for a half-wave symmetric orbit (its even
    ones are zero), every one from H up for the others.

    Returns
    -------
    float
        Relative to A_tau.
    """
    return float(omitted_harmonics(problem, x[None, :])[0])


def omitted_harmonics(problem, X):
    """omitted_harmonic of each row of X (n, 2H), at the problem's H.

    Returns
    -------
    ndarray, shape (n,)
        Relative to A_tau.
    """
    return _torque_harmonics(problem, X)[0]


def _torque_harmonics(problem, X):
    """(omitted_harmonics, the torque's harmonic at the highest kept order over A_tau) of each row of X."""
    samples = CHECK_OVERSAMPLING * problem.samples
    F = np.abs(np.fft.rfft(_torque_series(problem, X, samples), axis=1)) * 2 / samples
    above = F[:, 2 * problem.harmonics + 1 :: 2] if problem.symmetric else F[:, problem.harmonics :]
    return above.max(axis=1) / problem.A_tau, F[:, problem.orders[-1]] / problem.A_tau


def _torque_series(problem, X, samples):
    """tau_ns(theta(t)) (n, samples) of each row, at the problem's H."""
    return law_samples(problem.nsee, time_samples(problem, X, samples))


def point_status(residual, omitted):
    """Whether each stored orbit meets its tolerances: "ok", "residual" (above RESIDUAL_TOL) or "truncated" (omitted above HB_RTOL).

    Parameters
    ----------
    residual, omitted : ndarray
        Over A_tau; omitted 0 for a one-harmonic balance.

    Returns
    -------
    ndarray of str
    """
    return np.where(residual > RESIDUAL_TOL, "residual", np.where(omitted > HB_RTOL, "truncated", "ok"))


def solve_fixed_frequency(problem, x, omega):
    """Damped Newton at fixed omega from x; returns the solution or raises.

    The step is halved until the residual norm decreases (backtracking), so
    a start far from the orbit does not throw the iteration away.

    Returns
    -------
    ndarray, shape (2H,)
        The coefficients that balance at omega.

    Raises
    ------
    RuntimeError
        If Newton does not converge.
    """
    R, R_x, _ = residual(problem, x, omega)
    for _ in range(NEWTON_MAX_ITER * 8):
        norm = np.linalg.norm(R)
        if norm <= NEWTON_TOL * problem.A_tau:
            return x
        dx = np.linalg.solve(R_x, R)
        lam = 1.0
        while lam > 1e-4:
            trial = x - lam * dx
            R_t, R_x_t, _ = residual(problem, trial, omega)
            if np.linalg.norm(R_t) < norm:
                break
            lam /= 2
        x, R, R_x = trial, R_t, R_x_t
    raise RuntimeError(f"harmonic balance did not converge at omega = {omega!r} rad/s")


class _Arc:
    """Pseudo-arclength machinery on scaled y = (x / x_ref, omega / omega_ref)."""

    def __init__(self, problem):
        self.p = problem
        self.scale = np.concatenate([np.full(2 * problem.harmonics, problem.x_ref), [problem.omega_ref]])
        self._last = (None, None)  # (y's bytes, its residual and Jacobian)

    def jacobian(self, y):
        # the tangent at a corrected point is the Jacobian the corrector's last
        # (converged) iterate evaluated: kept, not assembled again
        key = np.asarray(y, dtype=float).tobytes()
        if key == self._last[0]:
            return self._last[1]
        x, omega = y[:-1] * self.p.x_ref, y[-1] * self.p.omega_ref
        R, R_x, R_w = residual(self.p, x, omega)
        # residual in units of A_tau, derivatives by the scaled unknowns
        G = np.hstack([R_x * self.p.x_ref, R_w[:, None] * self.p.omega_ref]) / self.p.A_tau
        self._last = (key, (R / self.p.A_tau, G))
        return self._last[1]

    def tangent(self, y, previous):
        return arclength.tangent(self.jacobian, y, previous)

    def correct(self, y_pred, t):
        """Newton on R(y) = 0, t . (y - y_pred) = 0; (y, iterations) or (None, n).

        Compiled where the residual is (balance_kernel.arclength_correct,
        the same steps): the corrector is most of a continuation's time,
        and numpy's cost per call most of the corrector's.
        """
        p = self.p
        law = balance_kernel.compiled_law(p.nsee)
        if law is None or p.harmonics >= FFT_HARMONICS:
            return self.correct_numpy(y_pred, t)
        n = 2 * p.harmonics
        E, CS = _aft_tables(p.harmonics, p.samples, p.symmetric)
        F, G = np.empty(n), np.empty((n, n + 1))
        y_pred, t = np.ascontiguousarray(y_pred, dtype=float), np.ascontiguousarray(t, dtype=float)
        try:
            y, its, outcome = balance_kernel.arclength_correct(
                y_pred,
                t,
                p.x_ref,
                p.omega_ref,
                E,
                CS,
                p.orders,
                2 if p.symmetric else 1,
                p.J,
                p.D,
                p.A_tau,
                p.forcing_index,
                law,
                not p.symmetric,
                NEWTON_TOL,
                NEWTON_MAX_ITER,
                F,
                G,
            )
        except np.linalg.LinAlgError:  # a singular bordered system, as arclength.correct
            return None, NEWTON_MAX_ITER
        if outcome != 0:
            return None, its
        self._last = (y.tobytes(), (F, G))  # the tangent's Jacobian, as jacobian(y) keeps it
        return y, its

    def correct_numpy(self, y_pred, t):
        """``correct`` by arclength.correct on ``jacobian``: any law, any H (the compiled corrector's reference)."""
        return arclength.correct(self.jacobian, y_pred, t, NEWTON_TOL, NEWTON_MAX_ITER)


# How a piece of a branch ends (Branch.ends).
END_STATUSES = {
    "range_end": "the end of the sweep range",
    "torque_peak": "the deflection reaches the NSEE's torque-peak deflection, where its static range ends",
    "stalled": "the continuation stalled (its arclength step fell below the minimum)",
    "turned_back": "the continuation turned back out of the sweep range",
    "joined": "the continuation met the other piece",
}


@dataclass(frozen=True)
class Branch:
    """A continued branch of the multi-harmonic balance.

    Attributes
    ----------
    problem : Problem
        With the largest H used on the branch.
    omega : ndarray (n,)
        Frequency [rad/s] of each point, ordered along the curve from its
        omega -> 0 end (piece by piece).
    coefficients : ndarray (n, 2H)
        (a_1, b_1, a_3, b_3, ...) [rad] of theta, zero above a point's own H.
    harmonics : ndarray of int (n,)
        H of each point.
    omitted : ndarray (n,)
        Largest omitted harmonic of tau_hb over A_tau at each point.
    tangent_omega : ndarray (n,)
        omega component of the unit tangent (scaled, oriented from the
        omega -> 0 end): its sign changes at folds.
    folds : list of dict
        kind ("jump_down" at a local maximum of omega, "jump_up" at a local
        minimum), omega [rad/s], coefficients, harmonics, tangent_omega,
        index (of the stored point before it).
    piece : ndarray of int (n,)
        Which piece each point belongs to, 0 first along the curve.
    ends : list of dict
        Per piece: piece, start ("low": from the bottom of the range up,
        "high": from the top down), start_omega and end_omega [rad/s], and
        status, a key of END_STATUSES.
    failures : list of str
        Starts that did not converge, in words.
    """

    problem: Problem
    omega: np.ndarray
    coefficients: np.ndarray
    harmonics: np.ndarray
    omitted: np.ndarray
    tangent_omega: np.ndarray
    folds: list
    piece: np.ndarray
    ends: list
    failures: list


def _resize(v, harmonics):
    """A scaled (x, omega) vector with its coefficients cut or zero-padded to 2H."""
    out = np.zeros(2 * harmonics + 1)
    n = min(v.size - 1, 2 * harmonics)
    out[:n], out[-1] = v[:n], v[-1]
    return out


class _Continuation:
    """Pseudo-arclength continuation whose harmonic count follows the branch.

    After each accepted point, H rises (by H/4, at least 1) while the
    omitted harmonics exceed HB_RTOL, and falls by one while they stay below
    HB_RTOL / 100 (the margin keeps H from flickering). A fall is not
    tried where it would fail: the torque's harmonic at the highest kept
    order, which falling leaves omitted, is above DROP_MARGIN times
    HB_RTOL / 100 (the orbit at H - 1 changes it by the dropped
    coefficient's own share only). Where that estimate errs, H stays one
    higher than needed: the tolerance holds either way.
    """

    def __init__(self, base):
        self.base = base
        self.arcs = {}

    def arc(self, harmonics):
        if harmonics not in self.arcs:
            self.arcs[harmonics] = _Arc(replace(self.base, harmonics=harmonics))
        return self.arcs[harmonics]

    def omitted(self, y, harmonics):
        return omitted_harmonic(self.arc(harmonics).p, y[:-1] * self.base.x_ref)

    def _omitted_and_top(self, y, harmonics):
        om, top = _torque_harmonics(self.arc(harmonics).p, y[None, :-1] * self.base.x_ref)
        return float(om[0]), float(top[0])

    def adapt(self, y, t, harmonics):
        """(y, t, H, omitted) at the same arclength station with H adapted."""
        om, top = self._omitted_and_top(y, harmonics)
        while om > HB_RTOL and harmonics < MAX_HARMONICS:
            H = min(harmonics + max(1, harmonics // 4), MAX_HARMONICS)
            y_H, t_H = self._move(y, t, H)
            if y_H is None:
                break
            y, t, harmonics = y_H, t_H, H
            om, top = self._omitted_and_top(y, harmonics)
        while om < HB_RTOL / 100 and harmonics > MIN_HARMONICS and top <= DROP_MARGIN * HB_RTOL / 100:
            y_H, t_H = self._move(y, t, harmonics - 1)
            if y_H is None:
                break
            om_H, top_H = self._omitted_and_top(y_H, harmonics - 1)
            if om_H > HB_RTOL / 100:
                break
            y, t, harmonics, om, top = y_H, t_H, harmonics - 1, om_H, top_H
        return y, t, harmonics, om

    def _move(self, y, t, harmonics):
        arc = self.arc(harmonics)
        t_H = _resize(t, harmonics)
        t_H /= np.linalg.norm(t_H)
        y_H, _ = arc.correct(_resize(y, harmonics), t_H)
        if y_H is None:
            return None, None
        return y_H, arc.tangent(y_H, t_H)


def _start(cont, omega, side):
    """A first point at omega: Newton from the DF balance, H doubled from MIN_HARMONICS.

    It starts from the one-harmonic DF balance of the exact law on the
    branch connected to omega -> 0 (``side`` "low", an up-sweep's) or to
    omega -> inf ("high", a down-sweep's) (pipeline.solvers.first_harmonic).
    Raises ValueError or RuntimeError where there is no such start.
    """
    base = cont.base
    H = MIN_HARMONICS
    x = np.zeros(2 * H)
    law = first_harmonic.df_law(base.nsee, "exact")
    A, phi = first_harmonic.point_at_frequency(law, base.J, base.D, base.A_tau, omega, side)
    x[0], x[1] = -A * np.sin(phi), A * np.cos(phi)  # A sin(omega t - phi)
    while True:
        problem = cont.arc(H).p
        try:
            x = solve_fixed_frequency(problem, x, omega)
        except np.linalg.LinAlgError:
            raise RuntimeError(f"harmonic balance met a singular Jacobian at omega = {omega!r} rad/s") from None
        if omitted_harmonic(problem, x) <= HB_RTOL or H >= MAX_HARMONICS:
            break
        H = min(2 * H, MAX_HARMONICS)
        x = np.concatenate([x, np.zeros(2 * H - x.size)])
    y = np.concatenate([x / base.x_ref, [omega / base.omega_ref]])
    direction = np.zeros(y.size)
    direction[-1] = 1.0 if side == "low" else -1.0  # into the range
    return y, cont.arc(H).tangent(y, direction), H


def _refine_fold(arc, y, t):
    """The point after y (tangent t) where t_omega = 0, by Brent on the step."""

    def t_omega(s):
        if s == 0.0:
            return t[-1]
        y_s, _ = arc.correct(y + s * t, t)
        return arc.tangent(y_s, t)[-1]

    s_hi = STEP_MIN
    while np.sign(t_omega(s_hi)) == np.sign(t[-1]):
        s_hi *= 2
    s = brentq(t_omega, 0.0, s_hi, xtol=FOLD_STOP)
    y_s, _ = arc.correct(y + s * t, t)
    return y_s, arc.tangent(y_s, t)


def _deflection(arc, y):
    """max |theta(t)| [rad] of the scaled point y."""
    return float(deflection_amplitude(arc.p, y[None, :-1] * arc.p.x_ref)[0])


def _beyond(arc, y, theta_limit):
    """Whether max |theta(t)| of the scaled point y exceeds theta_limit [rad].

    The sum of the harmonics' amplitudes bounds the maximum: where it lies
    clearly below the limit (most points, far from the torque peak), the
    answer needs no samples of the orbit.
    """
    x = y[:-1] * arc.p.x_ref
    if np.sum(np.hypot(x[0::2], x[1::2])) * (1 + 1e-12) < theta_limit:
        return False
    return _deflection(arc, y) > theta_limit


def _refine_limit(arc, y, t, step, theta_limit):
    """The point between y and y + step t (tangent t) whose deflection is theta_limit."""

    def excess(s):
        y_s, _ = arc.correct(y + s * t, t)
        return np.inf if y_s is None else _deflection(arc, y_s) - theta_limit

    s = brentq(excess, 0.0, step, xtol=FOLD_STOP)
    y_s, _ = arc.correct(y + s * t, t)
    return y_s, arc.tangent(y_s, t)


def _refine_end(arc, y, t, step, omega_end):
    """The point between y and y + step t (tangent t) at frequency omega_end: a piece ends on the range's end."""
    omega_ref = arc.p.omega_ref

    def gap(s):
        y_s, _ = arc.correct(y + s * t, t)
        return np.nan if y_s is None else y_s[-1] * omega_ref - omega_end

    s = brentq(gap, 0.0, step, xtol=FOLD_STOP)
    y_s, _ = arc.correct(y + s * t, t)
    # polished at exactly omega_end, so that the piece ends on the range's end
    try:
        x = solve_fixed_frequency(arc.p, y_s[:-1] * arc.p.x_ref, omega_end)
        y_s = np.concatenate([x / arc.p.x_ref, [omega_end / omega_ref]])
    except (RuntimeError, np.linalg.LinAlgError):
        pass  # the corrector's point, within FOLD_STOP of the end
    return y_s, arc.tangent(y_s, t)


def _piece(cont, start, omega_lo, omega_hi, theta_limit, avoid=None):
    """Continue from ``start`` = (y, t, H) until the far end of [omega_lo, omega_hi].

    Returns (points, folds, status): points as (y, t, H, omitted) in the
    order traversed, folds with ``index`` into them, status a key of
    END_STATUSES. ``avoid`` (a scaled point) ends the piece as "joined" when
    it comes within JOIN_DISTANCE of it.
    """
    omega_ref = cont.base.omega_ref
    y, t, H = start
    up = t[-1] > 0
    y, t, H, om = cont.adapt(y, t, H)
    points, folds = [(y, t, H, om)], []
    step = STEP_INITIAL
    while (y[-1] * omega_ref < omega_hi) if up else (y[-1] * omega_ref > omega_lo):
        arc = cont.arc(H)
        y_new, its = arc.correct(y + step * t, t)
        t_new = None if y_new is None else arc.tangent(y_new, t)
        if y_new is None or (t_new @ t < 0.9 and step > STEP_MIN):
            step /= 2  # failed, or turned too sharply to trust
            if step < STEP_MIN:
                return points, folds, "stalled"
            continue
        if _beyond(arc, y_new, theta_limit):
            y_l, t_l = _refined(lambda: _refine_limit(arc, y, t, step, theta_limit), (y, t))
            points.append((y_l, t_l, H, cont.omitted(y_l, H)))
            return points, folds, "torque_peak"
        w_new = y_new[-1] * omega_ref
        if (w_new >= omega_hi) if up else (w_new <= omega_lo):
            y_e, t_e = _refined(lambda: _refine_end(arc, y, t, step, omega_hi if up else omega_lo), (y_new, t_new))
            points.append((y_e, t_e, H, cont.omitted(y_e, H)))
            return points, folds, "range_end"
        if np.sign(t_new[-1]) != np.sign(t[-1]):
            y_f, t_f = _refined(lambda: _refine_fold(arc, y, t), (y_new, t_new))
            kind = "jump_down" if t[-1] > 0 else "jump_up"  # a local maximum of omega, or a minimum
            folds.append(
                dict(
                    kind=kind,
                    omega=y_f[-1] * omega_ref,
                    coefficients=y_f[:-1] * cont.base.x_ref,
                    harmonics=H,
                    tangent_omega=t_f[-1],
                    index=len(points) - 1,
                )
            )
        y, t, H, om = cont.adapt(y_new, t_new, H)
        points.append((y, t, H, om))
        step = min(step * (1.5 if its <= 3 else 1.0), STEP_MAX)
        w = y[-1] * omega_ref
        if w < 0.5 * omega_lo or w > 2 * omega_hi:
            return points, folds, "turned_back"
        if avoid is not None and _distance(y, avoid) < JOIN_DISTANCE:
            return points, folds, "joined"
    return points, folds, "range_end"


CLOSE_DISTANCE = 3 * STEP_MAX  # scaled: back this close to its start, a family has closed
EVENT_STEP = 1e-4  # scaled: the step at most from the last point to an event's sign change
FOLLOW_ENDS = {
    "range_end": "it left the frequency range",
    "stalled": "the continuation stalled (its arclength step fell below the minimum)",
    "closed": "it came back to its start: a closed family (an isola)",
    "rejoined": "it returned to the half-wave symmetric orbits (its even part changed sign)",
    "torque_peak": "its deflection reached the NSEE's torque-peak deflection",
    "points": "it reached its point budget",
}


def follow(cont, start, omega_range, max_points, close_to=None, event=None, theta_limit=None):
    """Continue a family from ``start`` = (y, t, H) along t until one of FOLLOW_ENDS.

    The primary branch's step rule, fold refinement and harmonic count
    (``_piece``), for the families that branch off it (pipeline.solvers.subharmonic_orbits,
    pipeline.solvers.branch_switching).

    Parameters
    ----------
    cont : _Continuation
    start : (ndarray, ndarray, int)
        Scaled point, unit tangent and H.
    omega_range : (float, float)
        The problem's base frequency range [rad/s]; leaving it ends the run.
    max_points : int
    close_to : ndarray, optional
        A scaled point: back within CLOSE_DISTANCE of it (after leaving it)
        and past the closest approach to it, the run ends as "closed"; its
        last point lies past the start, so the points go round once.
    event : callable, optional
        event(y, y_ref) -> float, positive at y = y_ref: where it changes
        sign between two points, the step is cut until it is at most
        EVENT_STEP, and the run ends as "rejoined" at the point before (the
        caller locates the crossing: pipeline.solvers.branch_switching).
    theta_limit : float, optional
        Deflection [rad] whose crossing (located, kept) ends the run as "torque_peak".

    Returns
    -------
    (list, str)
        Points (y, t, H, fold) in the order traversed, fold "jump_down",
        "jump_up" or "" (a fold located between two steps is a point of
        its own), and the FOLLOW_ENDS key.
    """
    omega_ref = cont.base.omega_ref
    y, t, H = start
    points, step, left, d_last = [(y, t, H, "")], STEP_INITIAL, False, np.inf
    while len(points) < max_points:
        arc = cont.arc(H)
        y_new, its = arc.correct(y + step * t, t)
        t_new = None if y_new is None else arc.tangent(y_new, t)
        if y_new is None or (t_new @ t < 0.9 and step > STEP_MIN):
            step /= 2
            if step < STEP_MIN:
                return points, "stalled"
            continue
        if event is not None and event(y_new, y) < 0:
            # closing in on the crossing with shorter steps, so that the caller's extrapolation to it is short;
            # past it the corrector's hyperplane meets the other family too: stop before it
            if step > EVENT_STEP:
                step /= 4
                continue
            return points, "rejoined"
        if theta_limit is not None and _beyond(arc, y_new, theta_limit):
            y_l, t_l = _refined(lambda: _refine_limit(arc, y, t, step, theta_limit), (y, t))
            points.append((y_l, t_l, H, ""))
            return points, "torque_peak"
        if np.sign(t_new[-1]) != np.sign(t[-1]):  # a fold between: located by Brent along the arc, and kept
            y_f, t_f = _refined(lambda: _refine_fold(arc, y, t), (y_new, t_new))
            points.append((y_f, t_f, H, "jump_down" if t[-1] > 0 else "jump_up"))
        y, t, H, _ = cont.adapt(y_new, t_new, H)
        points.append((y, t, H, ""))
        step = min(step * (1.5 if its <= 3 else 1.0), STEP_MAX)
        w = y[-1] * omega_ref
        if not omega_range[0] <= w <= omega_range[1]:
            return points, "range_end"
        if close_to is not None:
            # closed once back near the start and past its closest approach to it
            d = _distance(y, close_to)
            left = left or d > 2 * CLOSE_DISTANCE
            if left and d < CLOSE_DISTANCE and d > d_last:
                return points, "closed"
            d_last = d
    return points, "points"


def _refined(refine, fallback):
    """refine(), or ``fallback`` (the step's own point) where its Brent search fails.

    A corrector that does not converge inside the step leaves the search
    without a bracket; the step's point is then the fold, limit or end, to
    the step's length (at most STEP_MAX), rather than an error.
    """
    try:
        return refine()
    except (ValueError, RuntimeError, TypeError, np.linalg.LinAlgError):
        return fallback


JOIN_DISTANCE = 3 * STEP_MAX  # scaled: a piece this close to the other's end has met it


def _distance(y, z):
    n = max(y.size, z.size) - 1
    return float(np.linalg.norm(_resize(y, n // 2) - _resize(z, n // 2)))


def branch(nsee, J, D, A_tau, omega_start, omega_end):
    """Continue the primary branch over omega_start .. omega_end, in pieces.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    J, D : float
        Inertia [kg m^2], damping [N m s/rad].
    A_tau : float
        Input torque amplitude [N m].
    omega_start, omega_end : float
        Frequency range [rad/s].

    Returns
    -------
    Branch
        Possibly with no points at all (both starts failed: see
        ``failures``).
    """
    x_ref = float(amplitude_from_torque(nsee.law("exact"), A_tau))
    cont = _Continuation(Problem(nsee, J, D, A_tau, MIN_HARMONICS, x_ref, omega_end))
    theta_limit = nsee.peak_deflection
    traced, failures = [], []
    for side, omega in (("low", omega_start), ("high", omega_end)):
        reached_top = bool(traced) and traced[0][3] == "range_end"
        try:
            start = _start(cont, omega, side)
        except (ValueError, RuntimeError) as err:
            if not reached_top:
                failures.append(f"no start at {omega / (2 * np.pi):.6g} Hz ({side} end): {err}")
            continue
        if reached_top and _distance(start[0], traced[0][1][-1][0]) < JOIN_DISTANCE:
            break  # the top's orbit is the first piece's end: one piece covers the range
        if _beyond(cont.arc(start[2]), start[0], theta_limit):
            failures.append(
                f"no start at {omega / (2 * np.pi):.6g} Hz ({side} end): the orbit there lies past the torque-peak deflection"
            )
            continue
        # a second piece stops where it meets the first's end; where the first reached the top on another
        # orbit (the resonant one, its fold above the range), the second is the branch under that fold
        avoid = traced[0][1][-1][0] if traced and traced[0][3] in ("stalled", "turned_back", "range_end") else None
        points, folds, status = _piece(cont, start, omega_start, omega_end, theta_limit, avoid)
        traced.append((side, points, folds, status))
    return _assemble(cont, traced, failures)


def _assemble(cont, traced, failures):
    """One Branch from the traced pieces, each ordered from the omega -> 0 end."""
    base = cont.base
    rows, folds, ends = [], [], []
    for k, (side, points, piece_folds, status) in enumerate(traced):
        n = len(points)
        if side == "high":  # traversed downwards: reverse it, and its tangents
            points = [(y, -t, H, om) for y, t, H, om in reversed(points)]
            piece_folds = [
                dict(f, tangent_omega=-f["tangent_omega"], index=n - 2 - f["index"]) for f in reversed(piece_folds)
            ]
        for f in piece_folds:
            folds.append(dict(f, index=f["index"] + len(rows)))
        ends.append(
            dict(
                piece=k,
                start=side,
                start_omega=float(points[0 if side == "low" else -1][0][-1] * base.omega_ref),
                end_omega=float(points[-1 if side == "low" else 0][0][-1] * base.omega_ref),
                status=status,
            )
        )
        rows += [(p, k) for p in points]
    H_max = max([p[2] for p, _ in rows], default=MIN_HARMONICS)
    pad = np.zeros(2 * H_max)
    X = np.array([_resize(p[0], H_max)[:-1] for p, _ in rows]).reshape(len(rows), 2 * H_max) * base.x_ref
    for f in folds:
        f["coefficients"] = np.concatenate([f["coefficients"], pad[f["coefficients"].size :]])
    return Branch(
        replace(base, harmonics=H_max),
        np.array([p[0][-1] for p, _ in rows]) * base.omega_ref,
        X,
        np.array([p[2] for p, _ in rows], dtype=int),
        np.array([p[3] for p, _ in rows]),
        np.array([p[1][-1] for p, _ in rows]),
        folds,
        np.array([k for _, k in rows], dtype=int),
        ends,
        failures,
    )


def time_samples(problem, X, samples):
    """theta(t) [rad], (n, samples), at t = T n / samples for each row of X.

    By the inverse real FFT of the coefficients (every sample at once, in
    O(samples log samples) a row and no basis), or on the basis where the
    sample count is too small to hold the problem's highest order.

    Parameters
    ----------
    samples : int
        Samples per period.

    Returns
    -------
    ndarray, shape (n, samples)
    """
    X = np.atleast_2d(X)
    orders = problem.orders
    if 2 * orders[-1] >= samples:
        return X @ problem.basis(samples).T
    spectrum = np.zeros((X.shape[0], samples // 2 + 1), dtype=complex)
    # a_k cos k tau + b_k sin k tau = Re[(a_k - i b_k) e^{i k tau}]; irfft divides by samples and doubles k >= 1
    spectrum[:, orders] = (X[:, 0::2] - 1j * X[:, 1::2]) * (samples / 2)
    if orders[0] == 0:
        spectrum[:, 0] = X[:, 0] * samples  # the mean a_0 (its sine b_0 is zero)
    return np.fft.irfft(spectrum, n=samples, axis=1)


def own_harmonics(X):
    """H of each row of X: its highest odd harmonic with a nonzero coefficient (1 for a zero row).

    Returns
    -------
    ndarray of int, shape (n,)
    """
    X = np.atleast_2d(X)
    nonzero = (X[:, 0::2] != 0) | (X[:, 1::2] != 0)
    return np.where(nonzero.any(axis=1), nonzero.shape[1] - np.argmax(nonzero[:, ::-1], axis=1), 1)


def _per_harmonics(problem, X, evaluate, outputs=1):
    """evaluate(problem at H, X's rows at H) for each row's own H, in X's row order.

    A row's orbit is the same at its own H as zero-padded to a larger one,
    and sampling it at its own H's sample count costs less. ``evaluate``
    returns one array, or ``outputs`` of them (then so does this, stacked).
    """
    X = np.atleast_2d(X)
    out = np.empty((outputs, X.shape[0]))
    own = own_harmonics(X)
    for h in np.unique(own):
        sel = own == h
        out[:, sel] = evaluate(replace(problem, harmonics=int(h)), X[sel, : 2 * h])
    return out[0] if outputs == 1 else out


def _check_samples(p, X_h):
    """theta(t) of each row on the oversampled grid the orbit's measures read."""
    return time_samples(p, X_h, CHECK_OVERSAMPLING * p.samples)


def _torque_rms(p, theta):
    return np.sqrt(np.mean(law_samples(p.nsee, theta) ** 2, axis=1))


def _stiffness_mean(p, theta):
    return law_samples(p.nsee, theta, stiffness=True).mean(axis=1)


def _peak(p, X_h, theta):
    out = np.empty(X_h.shape[0])
    balance_kernel.trig_peak(np.ascontiguousarray(X_h), np.ascontiguousarray(theta), p.orders.astype(float), out)
    return out


def orbit_measures(problem, X, stiffness=True):
    """(gain_rms, deflection_amplitude, mean_stiffness) of each row of X, from one set of samples of each orbit.

    Parameters
    ----------
    stiffness : bool, optional
        Whether to average k_ns too (else the third is None).

    Returns
    -------
    (ndarray, ndarray, ndarray or None)
        Each shape (n,): the gain (dimensionless), max |theta| [rad] and k_m [N m/rad].
    """

    def measures(p, X_h):
        theta = _check_samples(p, X_h)
        return (_torque_rms(p, theta), _peak(p, X_h, theta)) + ((_stiffness_mean(p, theta),) if stiffness else ())

    out = _per_harmonics(problem, X, measures, outputs=3 if stiffness else 2)
    return out[0] / (problem.A_tau / np.sqrt(2)), out[1], out[2] if stiffness else None


def initial_state(problem, X, omega):
    """(theta(0), theta'(0)) of each periodic orbit: where a simulation starts.

    Returns
    -------
    (ndarray, ndarray)
        theta(0) [rad] and theta'(0) [rad/s], shape (n,).
    """
    k = problem.orders
    return X[:, 0::2].sum(axis=1), (X[:, 1::2] * k).sum(axis=1) * omega


def gain_rms(problem, X):
    """RMS(tau_ns(theta)) / RMS(A_tau sin): the steady-state gain of Sec. IV.

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless.
    """
    return _per_harmonics(problem, X, lambda p, X_h: _torque_rms(p, _check_samples(p, X_h))) / (
        problem.A_tau / np.sqrt(2)
    )


def mean_stiffness(problem, X):
    """k_ns(theta(t)) averaged over the period [N m/rad]: how the orbit restores a mean offset.

    A small offset delta of the mean deflection obeys, averaged over the
    period, J delta'' + D delta' + k_m delta = 0 with k_m this average; at
    small amplitude k_m is tiny (the NSEE has no stiffness at theta = 0),
    and delta decays with the slow rate ~ k_m / D.

    Returns
    -------
    ndarray, shape (n,)
        k_m [N m/rad].
    """
    return _per_harmonics(problem, X, lambda p, X_h: _stiffness_mean(p, _check_samples(p, X_h)))


def deflection_amplitude(problem, X):
    """max |theta(t)| [rad] over the period, to rounding.

    The largest sample, then Newton on theta'(tau) = 0 from it: the
    maximum of the trigonometric polynomial itself, so it does not depend
    on the sample count (nor on zero padding to a larger H).
    Compiled: pipeline.solvers.balance_kernel.trig_peak.

    Returns
    -------
    ndarray, shape (n,)
        [rad].
    """
    return _per_harmonics(problem, X, lambda p, X_h: _peak(p, X_h, _check_samples(p, X_h)))


def critical_crossing(problem, X, omega):
    """Where the critical Floquet multiplier crosses the unit circle between two orbits of a branch.

    Between neighbouring orbits X[0] at omega[0] and X[1] at omega[1] (no
    fold between them, so the branch is a graph over omega there), Brent's
    method on omega finds the zero of |mu(omega)| - 1, each trial orbit
    solved at fixed omega from the straight line between the two: a
    symmetry-breaking point (mu = +1) or a period doubling (mu = -1).

    Parameters
    ----------
    X : ndarray, shape (2, 2H)
        The two orbits, at problem.harmonics.
    omega : ndarray, shape (2,)
        Their frequencies [rad/s].

    Returns
    -------
    (float, ndarray, complex)
        omega [rad/s], the orbit's coefficients and its critical multiplier.

    Raises
    ------
    ValueError, RuntimeError
        Where a trial orbit does not converge or the crossing is not bracketed.
    """

    def orbit(w):
        s = (w - omega[0]) / (omega[1] - omega[0])
        return solve_fixed_frequency(problem, (1 - s) * X[0] + s * X[1], w)

    def excess(w):
        mu = floquet_multipliers(problem, orbit(w)[None], np.array([w]))[0]
        return float(np.abs(mu).max() - 1)

    w = brentq(excess, *sorted(omega), xtol=1e-12 * max(abs(omega[0]), 1.0))
    x = orbit(w)
    mu = floquet_multipliers(problem, x[None], np.array([w]))[0]
    return w, x, mu[np.argmax(np.abs(mu))]


def bifurcation_records(problem, X, omega, H, kind, piece, critical, **fields):
    """A branch's folds and multiplier crossings, as records (nfr_orbits.json and its kin).

    The folds are where ``kind`` says; a crossing of the unit circle by the
    critical multiplier between two neighbouring points of one piece,
    neither a fold, is located by ``critical_crossing``.

    Parameters
    ----------
    X : ndarray, shape (n, 2 H_max)
    omega : ndarray, shape (n,)
        Base frequency [rad/s] of each point.
    H : ndarray of int, shape (n,)
    kind : ndarray of str, shape (n,)
        "jump_down" or "jump_up" at a fold, "" elsewhere.
    piece : ndarray of int, shape (n,)
    critical : ndarray, shape (n,)
        The critical multiplier's real part at each point.
    **fields
        Added to every record (the family's name, for one).

    Returns
    -------
    list of dict
        amplitude_Nm, kind ("jump_down", "jump_up", "symmetry_breaking",
        "period_doubling"), freq_Hz (the input's: nu times the base
        frequency), harmonics, coefficients [rad], multiplier (the critical
        one, real part), located (false where the crossing could not be
        refined: the nearer branch point instead), symmetric and nu (the
        problem's forcing order), in order of frequency.
    """
    nu = problem.forcing_order
    common = dict(amplitude_Nm=float(problem.A_tau), symmetric=problem.symmetric, nu=nu, **fields)

    def record(kind_i, w, h, x, mu, located):
        return dict(
            common,
            kind=kind_i,
            freq_Hz=float(nu * w / (2 * np.pi)),
            harmonics=int(h),
            coefficients=np.asarray(x)[: 2 * h].tolist(),
            multiplier=float(np.real(mu)),
            located=located,
        )

    out = [record(str(kind[i]), omega[i], H[i], X[i], critical[i], True) for i in np.flatnonzero(kind != "")]
    size = np.abs(critical) - 1
    for i in np.flatnonzero(
        (size[:-1] * size[1:] < 0) & (kind[:-1] == "") & (kind[1:] == "") & (piece[:-1] == piece[1:])
    ):
        h = int(max(H[i], H[i + 1]))
        try:
            w, x, mu = critical_crossing(replace(problem, harmonics=h), X[i : i + 2, : 2 * h], omega[i : i + 2])
            located = True
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            j = i if abs(size[i]) < abs(size[i + 1]) else i + 1
            w, x, mu, located = omega[j], X[j, : 2 * h], critical[j], False
        out.append(record("symmetry_breaking" if np.real(mu) > 0 else "period_doubling", w, h, x, mu, located))
    return sorted(out, key=lambda r: r["freq_Hz"])


def floquet_multipliers(problem, X, omega):
    """Floquet multipliers (n, 2) of each periodic orbit, by RK4 on Hill's equation.

    J d'' + D d' + k_ns(theta(t)) d = 0 from the two unit initial states
    over one period: the columns of the monodromy matrix. The step count
    follows pipeline.solvers.simulate's rule, rounded up to a power of two so that
    orbits share a phase grid.

    Returns
    -------
    ndarray, shape (n, 2), complex
        The monodromy's eigenvalues.
    """
    omega = np.asarray(omega, dtype=float)
    J, D = problem.J, problem.D
    M = steps_per_period(omega, fastest_natural_frequency(problem.nsee, J))
    M = 2 ** np.ceil(np.log2(M)).astype(int)
    mu = np.empty((omega.size, 2), dtype=complex)
    for m in np.unique(M):
        sel = np.flatnonzero(M == m)
        k = law_samples(problem.nsee, time_samples(problem, X[sel], 2 * m), stiffness=True)  # at every half step
        k = np.concatenate([k, k[:, :1]], axis=1)
        h = 2 * np.pi / omega[sel] / m
        monodromy = np.empty((sel.size, 2, 2))
        simulation_kernel.hill_monodromy(k, h, J, D, monodromy, numba.get_num_threads())
        mu[sel] = np.linalg.eigvals(monodromy)
    return mu
