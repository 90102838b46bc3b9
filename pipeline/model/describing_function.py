"""The describing function N_tau(A) and the amplitude inversion A(A_tau).

Paper Sec. III (eq. df) and Sec. IV-B (eq. nr). Every DF of the pipeline
comes from here, in one of two forms:

- ``describing_function(nsee, A, law_name)``: N(A) of the Maclaurin law
  (closed form, eq. df) or of the exact law (numerical: a doubling
  trapezoid, then adaptive quadrature), for any array of A;
- ``df_law(nsee, law_name)``: the same N(A) as a DFLaw, with the slope of
  its first harmonic that the balances need (pipeline.solvers.first_harmonic),
  evaluated for the NSEE's own laws by the compiled twin of the trapezoid
  (``df_trapezoid``, numba; the numpy rule where it does not converge).
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from pipeline.model.elastic_element import compiled_law, compiled_stiffness, compiled_torque
from pipeline.model.increasing_root import increasing_root
from pipeline.model.result_names import DF_STIFFNESS, PAPER_DF

# Trapezoidal nodes per half period the numerical DF starts from, and the
# agreement it requires between successive doublings of that count.
DF_POINTS = 128
DF_RTOL = 1e-13
DF_MAX_POINTS = 2**16
# Piecewise laws: Gauss-Legendre nodes per smooth piece to start from, and
# the relative tolerance of the adaptive quadrature the others fall back to.
_GL_POINTS = 16
_GL_MAX_POINTS = 2**10
DF_ADAPTIVE_RTOL = 1e-10
# Entries of the sampled (theta, tau) table that seeds the Newton iteration.
TABLE_POINTS = 64


def describing_function_maclaurin(nsee, A, xp=np):
    """Closed-form N_tau(A) [N m/rad] of the Maclaurin law. Implements eq. (df).

    Eq. (df) reads n k_s beta {1 + (2 alpha/A^2)(1/sqrt(1 + A^2/alpha) - 1)},
    which cancels catastrophically as A -> 0. With u = A^2/alpha and
    s = sqrt(1 + u) it equals n k_s beta u (s + 2) / (s (s + 1)^2), a form
    with no subtraction: accurate for any A >= 0, N(0) = 0.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    A : array_like
        Deflection amplitude [rad], A >= 0.
    xp : module, optional
        The namespace it is evaluated in (numpy; sympy for the proofs).

    Returns
    -------
    N : ndarray
        Describing-function stiffness [N m/rad], same shape as A.
    """
    u = A**2 / nsee.alpha
    s = xp.sqrt(1 + u)
    return nsee.torque_scale * u * (s + 2) / (s * (s + 1) ** 2)


def describing_function_numeric(torque, A, n_points=DF_POINTS, rtol=DF_RTOL, kinks=()):
    """First-harmonic describing function of any odd static law [N m/rad].

    N(A) = b_1 / A with b_1 = (1/pi) int_{-pi}^{pi} tau(A sin phi) sin phi dphi
    (eqs. fe2, b1; a_1 = 0 for a memoryless law), that is
    N(A) = (4 / (pi A)) int_0^{pi/2} f(phi) dphi, f = tau(A sin phi) sin phi.

    Supported: odd, memoryless laws, bounded on [-A, A] and piecewise
    smooth (finitely many kinks or jumps), such as the NSEE's laws, a
    saturation, a dead zone, an end stop or a preloaded spring. Three rules:

    - ``kinks`` given (the deflections > 0 where the law or a derivative
      jumps): Gauss-Legendre on each smooth piece of [0, pi/2], split at
      phi_k = arcsin(theta_k / A), nodes doubled to ``rtol``;
    - otherwise the trapezoidal rule on [0, pi), spectrally accurate for a
      periodic analytic f (f has period pi and f(pi - phi) = f(phi), so only
      [0, pi/2] is evaluated); nodes double until the rule agrees with the
      one on half its nodes to ``rtol``, so laws with a singularity close to
      the real axis (R close to r) are handled as accurately as Table I's;
    - where that has not converged with 65536 nodes (a kink the caller did
      not declare defeats the trapezoid's spectral convergence), adaptive
      Gauss-Kronrod quadrature (scipy.integrate.quad_vec) to
      DF_ADAPTIVE_RTOL. Its error estimate trusts the Kronrod rule across
      the kink, so expect about 1e-9 relative there (1.1e-9 for a
      saturation at A = 3.75 times its limit, tests/test_describing.py);
      declare the kinks for machine precision.

    Parameters
    ----------
    torque : callable
        Odd, vectorised law theta [rad] -> tau [N m].
    A : array_like
        Deflection amplitude [rad], A > 0.
    n_points : int
        Initial trapezoidal nodes over the half period, a multiple of 4.
    rtol : float
        Relative agreement required between successive node counts.
    kinks : sequence of float
        Deflections [rad] > 0 at which the law is not smooth.

    Returns
    -------
    N : ndarray
        Same shape as A.

    Raises
    ------
    ValueError
        For A <= 0, or a law that is not finite on [-A, A].
    RuntimeError
        If no rule reaches its tolerance: the law is not piecewise smooth.
    """
    A = np.asarray(A, dtype=float)
    if np.any(~(A > 0)):
        raise ValueError(f"describing function needs A > 0, got min A = {A.min()!r}")
    if len(kinks):
        return _piecewise_df(torque, A, np.sort(np.asarray(kinks, dtype=float)), rtol)

    def trapezoid(amp, m):
        # (2 / (pi A)) int_0^pi f dphi ~ (2 / (m A)) sum_j f(pi j / m), folded
        # onto j = 1 .. m/2 (f(0) = 0, f(pi/2) counted once).
        j = np.arange(1, m // 2 + 1)
        weight = np.where(j == m // 2, 1.0, 2.0)
        sin_phi = np.sin(np.pi * j / m)
        f = _finite(torque(amp[..., None] * sin_phi), amp) * (weight * sin_phi)
        return 2.0 * f.sum(axis=-1) / (m * amp)

    flat = A.ravel()
    N = np.empty(flat.size)
    active = np.arange(flat.size)  # elements not yet converged
    m = n_points
    N_coarse = trapezoid(flat, m // 2)
    while active.size:
        N_fine = trapezoid(flat[active], m)
        done = np.abs(N_fine - N_coarse) <= rtol * np.abs(N_fine)
        N[active[done]] = N_fine[done]
        active, N_coarse = active[~done], N_fine[~done]
        if active.size and m >= DF_MAX_POINTS:
            N[active] = _adaptive_df(torque, flat[active])
            break
        m *= 2
    return N.reshape(A.shape)


def _finite(tau, A):
    """tau, or a ValueError naming the amplitude where the law is not finite."""
    bad = ~np.isfinite(tau)
    if np.any(bad):
        where = float(np.broadcast_to(A[..., None], tau.shape)[bad].flat[0])
        raise ValueError(
            f"the torque law is not finite on [-A, A] for A = {where!r} rad: the numerical describing function needs a bounded law"
        )
    return tau


def _piecewise_df(torque, A, kinks, rtol):
    """Eq. (b1) by Gauss-Legendre on the smooth pieces between declared kinks."""
    flat = A.ravel()
    # piece ends in phi: 0, arcsin(theta_k / A) for the kinks below A, pi/2
    ends = np.arcsin(np.minimum(kinks[None, :] / flat[:, None], 1.0))
    ends = np.concatenate([np.zeros((flat.size, 1)), ends, np.full((flat.size, 1), np.pi / 2)], axis=1)
    lo, hi = ends[:, :-1], ends[:, 1:]

    def gauss(m):
        t, w = np.polynomial.legendre.leggauss(m)
        phi = 0.5 * (hi - lo)[..., None] * t + 0.5 * (hi + lo)[..., None]  # (n, pieces, m)
        f = _finite(torque(flat[:, None, None] * np.sin(phi)), flat[:, None]) * np.sin(phi)
        return 4.0 / (np.pi * flat) * (0.5 * (hi - lo) * (f @ w)).sum(axis=1)

    m = _GL_POINTS
    N_coarse = gauss(m)
    while m < _GL_MAX_POINTS:
        m *= 2
        N = gauss(m)
        if np.all(np.abs(N - N_coarse) <= rtol * np.abs(N)):
            return N.reshape(A.shape)
        N_coarse = N
    raise RuntimeError(
        f"numerical describing function did not converge with {m} Gauss-Legendre nodes per piece: the law is not smooth between the kinks given"
    )


def _adaptive_df(torque, A):
    """Eq. (b1) by adaptive Gauss-Kronrod quadrature, for laws with undeclared kinks."""
    from scipy.integrate import quad_vec  # only for such laws: keeps scipy out of the common path

    def f(phi):
        return _finite(torque(A * np.sin(phi)), A) * np.sin(phi)

    integral, error = quad_vec(f, 0.0, np.pi / 2, epsabs=0.0, epsrel=DF_ADAPTIVE_RTOL, norm="max", limit=10000)
    if not error <= 10 * DF_ADAPTIVE_RTOL * np.max(np.abs(integral)):
        raise RuntimeError(
            f"numerical describing function did not converge (adaptive quadrature error {error:.2g}): the law is not piecewise smooth and bounded on [-A, A]"
        )
    return 4.0 / (np.pi * A) * integral


def describing_function(nsee, A, law_name):
    """N_tau(A) [N m/rad] for the named law of ``nsee``.

    ``"maclaurin"`` uses the closed form of eq. (df); ``"exact"`` the
    numerical DF of eq. (tns), which the paper does not derive.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    A : array_like
        DF (deflection) amplitude [rad], > 0.
    law_name : {"maclaurin", "exact"}
        Which torque law's DF.

    Returns
    -------
    ndarray
        N_tau(A) [N m/rad], the shape of ``A``.
    """
    if law_name == "maclaurin":
        return describing_function_maclaurin(nsee, np.asarray(A, dtype=float))
    return describing_function_numeric(nsee.law(law_name).torque, A)


def secant_stiffness(law, A):
    """Secant stiffness tau(A)/A [N m/rad] of a law at deflection A > 0.

    Parameters
    ----------
    law : pipeline.model.elastic_element.TorqueLaw
    A : array_like
        Deflection [rad], > 0.

    Returns
    -------
    ndarray
        tau(A) / A [N m/rad], the shape of ``A``.
    """
    A = np.asarray(A, dtype=float)
    return law.torque(A) / A


def amplitude_from_torque(law, A_tau, table_points=TABLE_POINTS):
    """Deflection amplitude A [rad] whose static torque is A_tau. Eq. (nr).

    As in the paper, a table of (theta_i, tau(theta_i)) is sampled in
    advance and the Newton-Raphson step of eq. (nr),
    A = theta_i - (tau(theta_i) - A_tau) / tau'(theta_i), starts from the
    entry nearest A_tau. Unlike the paper's single step, it iterates to
    machine precision, and a step that leaves the bracket of table entries
    around the root (or meets tau' = 0, as at theta = 0) is replaced by
    bisection (pipeline.solvers.roots), so it never diverges or leaves
    [0, law.theta_max].

    Parameters
    ----------
    law : pipeline.model.elastic_element.TorqueLaw
    A_tau : array_like
        Torque amplitudes [N m], 0 <= A_tau <= law.torque(law.theta_max).
    table_points : int
        Entries of the sampled table.

    Returns
    -------
    A : ndarray
        Same shape as A_tau.
    """
    A_tau = np.asarray(A_tau, dtype=float)
    theta_tab = np.linspace(0.0, law.theta_max, table_points)
    tau_tab = law.torque(theta_tab)
    bad = ~((A_tau >= 0) & (A_tau <= tau_tab[-1]))
    if np.any(bad):
        raise ValueError(
            f"torque amplitude {A_tau[bad].flat[0]!r} N m is outside [0, {tau_tab[-1]!r}] N m, the static range of the {law.name} law"
        )
    hi_idx = np.clip(np.searchsorted(tau_tab, A_tau), 1, table_points - 1)
    lo, hi = theta_tab[hi_idx - 1], theta_tab[hi_idx]
    nearer_lo = (A_tau - tau_tab[hi_idx - 1]) <= (tau_tab[hi_idx] - A_tau)
    theta = np.where(nearer_lo, lo, hi)  # theta_i: the nearest table entry
    return increasing_root(lambda x, i: law.torque(x) - A_tau.ravel()[i], lambda x, i: law.stiffness(x), lo, hi, theta)


# The DF model's stiffness choices (DF_STIFFNESS, INVERSIONS, PAPER_DF) are
# names the results share: pipeline/model/result_names.py.


def df_stiffness(nsee, A_tau, stiffness_name, inversion):
    """N [N m/rad] of the DF model at torque amplitude A_tau [N m].

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    A_tau : array_like
        Torque amplitudes [N m].
    stiffness_name : str
        One of DF_STIFFNESS: which N of A.
    inversion : str
        One of INVERSIONS: the law whose static torque equals A_tau at A.

    Returns
    -------
    ndarray
        N [N m/rad], the shape of ``A_tau``.
    """
    A_tau = np.asarray(A_tau, dtype=float)
    A = amplitude_from_torque(nsee.law(inversion), A_tau)
    if stiffness_name == "df_maclaurin":
        return describing_function_maclaurin(nsee, A)
    if stiffness_name == "df_exact":
        return describing_function_numeric(nsee.torque, A)
    if stiffness_name == "secant":
        return A_tau / A
    raise ValueError(f"unknown DF stiffness {stiffness_name!r}; expected one of {DF_STIFFNESS}")


SCHEDULING_GRID_POINTS = 25


def scheduling_grid(nsee, torque_amplitudes_Nm):
    """The DF amplitudes an LPV model of eq. (lpv) is scheduled over, and N_tau there.

    SCHEDULING_GRID_POINTS amplitudes A evenly from A(A_tau) at the smallest
    to A(A_tau) at the largest torque amplitude (eq. (nr)), plus each torque
    amplitude's own A: results/lpv.json's grid, and the scheduled
    controller's.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    torque_amplitudes_Nm : array_like
        The params file's torque amplitudes [N m], increasing.

    Returns
    -------
    (ndarray, ndarray)
        A [rad], increasing, and N_tau(A) [N m/rad] of eq. (df).
    """
    amps = np.asarray(torque_amplitudes_Nm, dtype=float)
    own = amplitude_from_torque(nsee.law(PAPER_DF[1]), amps)
    A = np.unique(np.concatenate([np.linspace(own[0], own[-1], SCHEDULING_GRID_POINTS), own]))
    return A, describing_function_maclaurin(nsee, A)


# Integrands of the DF trapezoid (df_trapezoid's ``integrand``).
EXACT_TORQUE, EXACT_STIFFNESS_MOMENT, MACLAURIN_STIFFNESS_MOMENT = 0, 1, 2


@njit(cache=True, inline="always")
def _integrand(theta, integrand, law, alpha):
    # tau(theta), or k(theta) theta: the law whose DF is T(A) = N(A) A, or the one whose DF is T'(A)
    if integrand == EXACT_TORQUE:
        return compiled_torque(theta, law)
    if integrand == EXACT_STIFFNESS_MOMENT:
        return compiled_stiffness(theta, law) * theta
    # pipeline.model.elastic_element.NSEE.stiffness_maclaurin, operation for operation, times theta
    t2 = theta * theta
    return law[4] * t2 * (3 * alpha + t2) / ((alpha + t2) * (alpha + t2)) * theta


def trapezoid_sines(max_points):
    """sin(pi j / max_points), j = 0 .. max_points / 2: the nodes of every rule of df_trapezoid.

    The rule with m nodes (a power of two below max_points, r = max_points
    / m) uses sin(pi j / m) = the entry j r, bit for bit: pi j r and
    max_points differ from pi j and m by the same power of two.

    Parameters
    ----------
    max_points : int
        The finest rule's node count, a power of two.

    Returns
    -------
    ndarray, shape (max_points / 2 + 1,)
    """
    return np.sin(np.pi * np.arange(max_points // 2 + 1) / max_points)


@njit(cache=True)
def df_trapezoid(A, integrand, law, alpha, n_points, rtol, sines, N, status):
    """First-harmonic DF of an NSEE law by the doubling trapezoid rule.

    pipeline.model.describing_function.describing_function_numeric's trapezoid, element
    by element: N(A) = (2 / (m A)) sum_j w_j f(pi j / m), f(phi) =
    tau(A sin phi) sin phi on j = 1 .. m/2 (w = 2, and 1 at phi = pi/2),
    m doubled from ``n_points`` until two successive rules agree to
    ``rtol``. A doubling reuses the nodes it already has (every other
    node of the finer rule), so each node is evaluated once.

    Parameters
    ----------
    A : ndarray, shape (n,)
        Amplitudes [rad], > 0.
    integrand : int
        EXACT_TORQUE (N of eq. tns), EXACT_STIFFNESS_MOMENT (the slope
        dT/dA of the exact law) or MACLAURIN_STIFFNESS_MOMENT (that of
        eq. mac).
    law : ndarray, shape (6,)
        pipeline.model.elastic_element.law_constants of the NSEE.
    alpha : float
        The NSEE's alpha [rad^2] (the Maclaurin law's).
    n_points : int
        First node count m over the half period, a power of two.
    rtol : float
        Agreement required between successive rules.
    sines : ndarray
        trapezoid_sines(max_points): the largest node count is max_points.
    N : ndarray, shape (n,)
        Filled with the DF [N m/rad].
    status : ndarray of int, shape (n,)
        Filled with 0 (converged), 1 (not converged at max_points: the
        caller's adaptive rule takes over) or 2 (the law is not finite on
        [-A, A]).

    Returns
    -------
    None
        The results are in ``N`` and ``status``.
    """
    max_points = 2 * (sines.size - 1)
    for i in range(A.size):
        a = A[i]
        status[i] = 0
        # the m/2-node rule's sum: j = 1 .. m/4 at pi j / (m/2)
        m = n_points // 2
        stride = max_points // m
        total = 0.0
        for j in range(1, m // 2 + 1):
            s = sines[j * stride]
            total += _integrand(a * s, integrand, law, alpha) * ((1.0 if j == m // 2 else 2.0) * s)
        coarse = 2.0 * total / (m * a)
        while True:
            m *= 2
            stride = max_points // m
            # the new (odd) nodes of the m-node rule; the even ones are the previous rule's
            for j in range(1, m // 2 + 1, 2):
                s = sines[j * stride]
                total += _integrand(a * s, integrand, law, alpha) * (2.0 * s)
            fine = 2.0 * total / (m * a)
            if not math.isfinite(fine):
                status[i] = 2
                break
            if abs(fine - coarse) <= rtol * abs(fine):
                break
            if m >= max_points:
                status[i] = 1
                break
            coarse = fine
        N[i] = fine


@dataclass(frozen=True)
class DFLaw:
    """A describing function N(A) with the slope of its first harmonic.

    Attributes
    ----------
    name : str
    N : callable
        A [rad] -> N(A) [N m/rad].
    slope : callable
        A [rad] -> dT/dA [N m/rad], T(A) = N(A) A.
    A_max : float
        Largest amplitude [rad] the balance may use: the static range of
        the NSEE (its torque peak), beyond which T need not increase.
    """

    name: str
    N: Callable
    slope: Callable
    A_max: float


def df_law(nsee, law_name):
    """The DF of the ``"maclaurin"`` (closed form, eq. df) or ``"exact"`` law.

    dT/dA = (1/pi) int k(A sin p) sin^2 p dp, the DF of the odd law
    k(theta) theta divided by nothing: it is evaluated by the same
    spectrally accurate trapezoid rule as the numerical DF
    (pipeline.model.describing_function.describing_function_numeric), compiled for the
    NSEE's own laws (pipeline.model.describing_function.df_trapezoid).

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
        Or any object with ``law(name)`` (then numpy's rule throughout).
    law_name : {"maclaurin", "exact"}

    Returns
    -------
    DFLaw
        N(A), its slope dT/dA and the largest A it holds to, for the balances.
    """
    torque_law = nsee.law(law_name)
    compiled = compiled_law(nsee) is not None

    def slope(A):
        if compiled:
            which = EXACT_STIFFNESS_MOMENT if law_name == "exact" else MACLAURIN_STIFFNESS_MOMENT
            return _compiled_df(nsee, which, lambda th: torque_law.stiffness(th) * th, A)
        return describing_function_numeric(lambda th: torque_law.stiffness(th) * th, A)

    if law_name == "maclaurin":
        return DFLaw(
            "df_maclaurin",
            lambda A: describing_function_maclaurin(nsee, np.asarray(A, dtype=float)),
            slope,
            torque_law.theta_max,
        )
    if compiled:
        return DFLaw(
            "df_exact",
            lambda A: _compiled_df(nsee, EXACT_TORQUE, torque_law.torque, A),
            slope,
            torque_law.theta_max,
        )
    return DFLaw("df_exact", lambda A: describing_function_numeric(torque_law.torque, A), slope, torque_law.theta_max)


_SINES = trapezoid_sines(DF_MAX_POINTS)


def _compiled_df(nsee, integrand, law, A):
    """describing_function_numeric(law, A) by the compiled trapezoid, numpy's rules where it does not converge."""
    A = np.asarray(A, dtype=float)
    flat = np.ascontiguousarray(A.ravel())
    if np.any(~(flat > 0)):
        raise ValueError(f"describing function needs A > 0, got min A = {flat.min()!r}")
    N, status = np.empty(flat.size), np.empty(flat.size, dtype=np.int64)
    df_trapezoid(flat, integrand, compiled_law(nsee), nsee.alpha, DF_POINTS, DF_RTOL, _SINES, N, status)
    if np.any(status):  # not finite, or not converged: numpy's rule says so, or goes on to adaptive quadrature
        N[status != 0] = describing_function_numeric(law, flat[status != 0])
    return N.reshape(A.shape)


def linear_law(k, A_max=np.inf):
    """N(A) = k: a linear spring, whose balance is eq. (seatf) exactly.

    Parameters
    ----------
    k : float
        Spring rate [N m/rad].
    A_max : float
        Largest A [rad] the law holds to.

    Returns
    -------
    DFLaw
    """
    return DFLaw("linear", lambda A: np.full(np.shape(A), float(k)), lambda A: np.full(np.shape(A), float(k)), A_max)
