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

Its branches are continued by pipeline.solvers.branch_continuation, measured by
pipeline.solvers.orbit_measures, and their stability is pipeline.solvers.floquet's.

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

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pipeline.model import elastic_element
from pipeline.solvers import balance_kernel

HB_RTOL = 1e-6  # omitted harmonics of tau_hb, relative to A_tau
RESIDUAL_TOL = 1e-9  # a stored orbit's balance residual over A_tau
MIN_HARMONICS = 3  # H: odd harmonics 1, 3, 5 at least
MAX_HARMONICS = 64
FFT_HARMONICS = 64  # from this H up, the compiled residual sums by FFT: fewer operations than the direct sums from about here (make bench)
SAMPLES_PER_ORDER = 8  # AFT time samples per harmonic order (2H of them per odd harmonic)
CHECK_OVERSAMPLING = 4  # samples for the omitted-harmonic check, relative to the AFT's
NEWTON_TOL = 1e-12  # corrector: scaled residual norm
NEWTON_MAX_ITER = 12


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
    law = elastic_element.compiled_law(problem.nsee)
    if law is None:
        return residual_numpy(problem, x, omega)
    n = 2 * problem.harmonics
    R, R_x, R_w = np.empty(n), np.empty((n, n)), np.empty(n)
    x = np.ascontiguousarray(x, dtype=float)
    step = 2 if problem.symmetric else 1
    if problem.harmonics < FFT_HARMONICS:
        E, CS = aft_tables(problem.harmonics, problem.samples, problem.symmetric)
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
def aft_tables(harmonics, samples, symmetric=True):
    """The basis E and the table [cos m tau_n, sin m tau_n] of the compiled AFT.

    m = 0, 2, .. 4H - 2 for a half-wave symmetric orbit (odd orders), or 0, 1, .. 2H - 2.

    Parameters
    ----------
    harmonics : int
        H, the harmonic count.
    samples : int
        AFT time samples per period.
    symmetric : bool
        Odd orders only (half-wave symmetry), or every order from the mean.

    Returns
    -------
    E : ndarray, shape (samples, 2H)
        The basis: theta(tau_n) = E x.
    CS : ndarray, shape (samples, 2 len(m))
        [cos m tau_n, sin m tau_n].
    """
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
    law = elastic_element.compiled_law(nsee)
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
    return torque_harmonics(problem, X)[0]


def torque_harmonics(problem, X):
    """The omitted harmonics of each row of X, and its torque's harmonic at the highest kept order.

    Returns
    -------
    omitted : ndarray, shape (n,)
        The largest omitted harmonic of tau_ns(theta(t)) over A_tau.
    top : ndarray, shape (n,)
        The torque's harmonic at the highest kept order, over A_tau.
    """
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
