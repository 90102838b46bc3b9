"""Floquet stability of the multi-harmonic orbits, and the bifurcations where it changes.

The Floquet multipliers of the periodic orbit, from the
monodromy matrix of the variational (Hill) equation
J d'' + D d' + k_ns(theta(t)) d = 0 over one period, integrated by RK4 on
the same step rule as pipeline.solvers.simulate. Their product is exp(-D T / J)
(Liouville); the orbit is stable when both lie inside the unit circle.

Its parameters (problem, x, X, omega) are pipeline.solvers.harmonic_balance's.
"""

from dataclasses import replace

import numba
import numpy as np
from numba import njit, prange
from scipy.optimize import brentq

from pipeline.solvers.harmonic_balance import law_samples, solve_fixed_frequency, time_samples
from pipeline.solvers.simulate import fastest_natural_frequency, steps_per_period
from pipeline.solvers.simulation_kernel import hill_step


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
        hill_monodromy(k, h, J, D, monodromy, numba.get_num_threads())
        mu[sel] = np.linalg.eigvals(monodromy)
    return mu


@njit(cache=True, parallel=True)
def hill_monodromy(k, h, J, D, monodromy, threads):
    """Monodromy matrices of Hill's equation J d'' + D d' + k(t) d = 0 over one period.

    Classical RK4 (rk4.rk4_step's stages) over m steps of ``h`` from the two
    unit initial states; the Floquet multipliers of pipeline.solvers.harmonic_balance.

    Parameters
    ----------
    k : ndarray, shape (n, 2 m + 1)
        The tangent stiffness [N m/rad] along each orbit at every half step.
    h : ndarray, shape (n,)
        Step [s] of each orbit.
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    monodromy : ndarray, shape (n, 2, 2)
        Filled with each orbit's monodromy, rows (d, d'), a column per start.
    threads : int
        Threads to split the orbits over.

    Returns
    -------
    None
        The matrices are in ``monodromy``.
    """
    n, m = k.shape[0], (k.shape[1] - 1) // 2
    for t in prange(threads):
        for i in range(t, n, threads):
            for col in range(2):
                d, v = (1.0, 0.0) if col == 0 else (0.0, 1.0)
                for s in range(m):
                    k5 = k[i, 2 * s + 1]
                    d, v = hill_step(d, v, k[i, 2 * s], k5, k5, k[i, 2 * s + 2], h[i], J, D)
                monodromy[i, 0, col], monodromy[i, 1, col] = d, v
