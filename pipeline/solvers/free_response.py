"""The undamped free response of the NSEE: backbone curves, three ways.

Beyond the paper. J theta'' + tau_ns(theta) = 0 (eq. tns without damping
or input) has a periodic orbit of every amplitude A, and its frequency
omega(A), the backbone, is where the forced resonance of a lightly damped
actuator bends:

- exact: the period by quadrature of the energy integral,
  T(A) = 4 int_0^A dtheta / sqrt(2 (V(A) - V(theta)) / J), with V the
  springs' elastic energy (``NSEE.potential_energy``);
- harmonic balance: the orbit theta = sum_k a_k cos(k omega t) over the
  odd harmonics (time-symmetric, half-wave symmetric), balanced by the AFT
  residual of pipeline.solvers.harmonic_balance with D = 0 and no input, and
  theta(0) = sum_k a_k = A; H is raised until the omitted harmonics are
  below multiharmonic.HB_RTOL of the orbit's first-harmonic torque;
- describing function: omega = sqrt(N(A) / J), the first-harmonic balance
  of the same orbit (eq. df for the Maclaurin law, the numerical DF for the
  exact one), which is the paper's natural frequency at the deflection A.

Shared parameters
-----------------
nsee : pipeline.model.elastic_element.NSEE
J : float
    Actuator inertia [kg m^2].
A : ndarray
    Orbit amplitudes max |theta| [rad], in (0, pi).
"""

from dataclasses import replace

import numpy as np

from pipeline.model.describing_function import describing_function
from pipeline.solvers import harmonic_balance

PERIOD_RTOL = 1e-13  # Gauss-Legendre nodes doubled until the period agrees to this
_GL_START, _GL_MAX = 16, 4096
NEWTON_TOL = 1e-13  # free-orbit residual, relative to its first-harmonic torque
NEWTON_MAX_ITER = 30


def energy_drop(nsee, A, gap):
    """V(A) - V(A - gap) [J], without the cancellation of subtracting two energies.

    V = n k_s s^2 / 2 with s = l_s - (R - r) (NSEE.potential_energy), so V(A) - V(theta) =
    n k_s (s_A - s_theta)(s_A + s_theta) / 2 and s_A - s_theta =
    4 R r sin(gap / 2) sin((A + theta) / 2) / (l_A + l_theta) (eq. ls).

    Parameters
    ----------
    gap : ndarray
        A - theta [rad], >= 0, broadcast against A.

    Returns
    -------
    ndarray
        [J].
    """
    theta = A - gap
    R, r = nsee.R, nsee.r
    l_A, l_theta = nsee.spring_length(A), nsee.spring_length(theta)
    d_s = 4 * R * r * np.sin(gap / 2) * np.sin((A + theta) / 2) / (l_A + l_theta)
    s_sum = nsee.stretch(A) + nsee.stretch(theta)
    return 0.5 * nsee.n_springs * nsee.k_s * d_s * s_sum


def exact_frequency(nsee, J, A):
    """omega(A) [rad/s] of the free orbit of amplitude A, by quadrature of the energy integral.

    With theta = A sin(phi), T = 4 int_0^{pi/2} A cos(phi) dphi /
    sqrt(2 (V(A) - V(A sin phi)) / J), whose integrand is analytic on the
    closed interval (near phi = pi/2 both A cos phi and the root of the
    energy drop vanish like pi/2 - phi), so Gauss-Legendre converges
    geometrically; nodes double until T agrees to PERIOD_RTOL.

    Returns
    -------
    ndarray
        omega [rad/s], the shape of A; NaN where the rule has not
        converged in _GL_MAX nodes.
    """
    A = np.asarray(A, dtype=float)

    def period(m):
        t, w = np.polynomial.legendre.leggauss(m)
        psi = np.pi / 4 * (t + 1)  # pi/2 - phi on (0, pi/2)
        a = A[..., None]
        drop = energy_drop(nsee, a, 2 * a * np.sin(psi / 2) ** 2)  # A - A sin(phi) = 2 A sin^2(psi / 2)
        return 4 * (np.pi / 4) * (a * np.sin(psi) / np.sqrt(2 * drop / J)) @ w

    m = _GL_START
    coarse = period(m)
    omega = np.full(A.shape, np.nan)
    todo = np.ones(A.shape, dtype=bool)
    while m < _GL_MAX and todo.any():
        m *= 2
        fine = period(m)
        done = todo & (np.abs(fine - coarse) <= PERIOD_RTOL * np.abs(fine))
        omega[done] = 2 * np.pi / fine[done]
        todo &= ~done
        coarse = fine
    return omega


def _free_system(problem, a, omega, A):
    """Residual (H + 1,) and Jacobian of the free orbit's cosine balance plus theta(0) = A."""
    x = np.zeros(2 * problem.harmonics)
    x[0::2] = a
    R, R_x, R_w = harmonic_balance.residual(problem, x, omega)
    F = np.concatenate([R[0::2], [a.sum() - A]])
    G = np.zeros((a.size + 1, a.size + 1))
    G[:-1, :-1], G[:-1, -1], G[-1, :-1] = R_x[0::2, 0::2], R_w[0::2], 1.0
    return F, G


def _solve_free(problem, a, omega, A, scale):
    """Newton on the free orbit at amplitude A from (a, omega); (a, omega, residual) or None."""
    for _ in range(NEWTON_MAX_ITER):
        F, G = _free_system(problem, a, omega, A)
        residual = np.linalg.norm(F[:-1]) / scale
        if residual <= NEWTON_TOL and abs(F[-1]) <= NEWTON_TOL * A:
            return a, omega, residual
        try:
            step = np.linalg.solve(G, F)
        except np.linalg.LinAlgError:
            return None
        a, omega = a - step[:-1], omega - step[-1]
        if not (np.all(np.isfinite(a)) and omega > 0):
            return None
    return None


def harmonic_balance_backbone(nsee, J, A):
    """The free orbit at each amplitude of the increasing A, by harmonic balance.

    Each amplitude starts from the previous orbit scaled to it (the first
    from the DF's one-harmonic orbit), with H raised from
    multiharmonic.MIN_HARMONICS until the omitted harmonics are below
    multiharmonic.HB_RTOL of the orbit's first-harmonic torque J omega^2 a_1.

    Returns
    -------
    dict of ndarray
        ``omega`` [rad/s], ``harmonics``, ``residual`` (relative to the
        first-harmonic torque), ``omitted`` (likewise) and ``status`` ("ok";
        "truncated": omitted harmonics above tolerance at
        multiharmonic.MAX_HARMONICS; "not_converged": NaN omega), one per A.
    """
    A = np.asarray(A, dtype=float)
    base = harmonic_balance.Problem(nsee, J, 0.0, 0.0, harmonic_balance.MIN_HARMONICS, 1.0, 1.0)
    out = dict(
        omega=np.full(A.size, np.nan),
        harmonics=np.zeros(A.size, dtype=int),
        residual=np.full(A.size, np.nan),
        omitted=np.full(A.size, np.nan),
        status=np.full(A.size, "not_converged", dtype=object),
    )
    a, omega, H = None, None, harmonic_balance.MIN_HARMONICS
    for i, amp in enumerate(A):
        if a is None:  # the DF's orbit: a_1 = A at sqrt(N(A) / J)
            a, omega = np.zeros(H), float(np.sqrt(describing_function(nsee, np.array([amp]), "exact")[0] / J))
            a[0] = amp
        else:
            a = a * (amp / A[i - 1])
        while True:
            problem = replace(base, harmonics=H)
            scale = J * omega**2 * abs(a[0])
            solved = _solve_free(problem, np.pad(a, (0, H - a.size)), omega, amp, scale)
            if solved is None:
                break
            a, omega, residual = solved
            x = np.zeros(2 * H)
            x[0::2] = a
            omitted = harmonic_balance.omitted_harmonic(replace(problem, A_tau=J * omega**2 * abs(a[0])), x)
            if omitted <= harmonic_balance.HB_RTOL or H >= harmonic_balance.MAX_HARMONICS:
                out["omega"][i], out["harmonics"][i], out["residual"][i], out["omitted"][i] = (
                    omega,
                    H,
                    residual,
                    omitted,
                )
                out["status"][i] = "ok" if omitted <= harmonic_balance.HB_RTOL else "truncated"
                break
            H = min(H + max(1, H // 4), harmonic_balance.MAX_HARMONICS)
        if solved is None:  # start the next amplitude afresh
            a, H = None, harmonic_balance.MIN_HARMONICS
    out["status"] = out["status"].astype(str)
    return out
