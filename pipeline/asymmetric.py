"""The asymmetric periodic orbits of the exact model: branch switching and continuation.

Beyond the paper. The primary orbit of J theta'' + D theta' + tau_ns(theta)
= A_tau sin(omega t) (eq. tns) is half-wave symmetric,
theta(t + T/2) = -theta(t), with odd harmonics only (pipeline.multiharmonic).
Where a real Floquet multiplier of it passes +1 away from a fold (a
symmetry-breaking point, nfr_orbits.json) a pair of orbits without that
symmetry is born: they carry the mean and the even harmonics. They are
balanced over every order 0, 1, ..., H - 1 (multiharmonic.Problem with
``symmetric=False``), with the same AFT, continuation, harmonic count and
Floquet multipliers as the primary orbit.

Branch switching. The symmetric orbit, embedded in the full balance (its
odd orders in place, the even ones zero), solves it; at the
symmetry-breaking point the full Jacobian in x is singular with a null
vector phi in the even orders (the odd block is regular away from a fold:
the symmetric stiffness k_ns(theta(t)) has only even harmonics, so it does
not couple odd and even orders). The symmetric branch's tangent lies in
the odd orders and omega, the new branch's in phi: the first point is
corrected on the hyperplane phi . (y - y_b) = SWITCH_STEP, which the
symmetric branch never meets, so Newton can only land on the new branch.

The symmetry S: theta(t) -> -theta(t + T/2) maps each asymmetric orbit to
its mirror image (the even coefficients' signs flipped), with the same
gain, deflection and multipliers; one of the two is computed. A family
ends where it returns to the symmetric orbits, at another
symmetry-breaking point (its even part changes sign: "rejoined"), or at
one of multiharmonic.FOLLOW_ENDS.

Shared parameters
-----------------
problem : multiharmonic.Problem
    The symmetric balance of the orbit at the bifurcation point.
x : ndarray, shape (2H,)
    Its coefficients (a_1, b_1, a_3, b_3, ...) [rad].
omega : float
    Its frequency [rad/s].
"""

from dataclasses import replace

import numpy as np

from pipeline import multiharmonic as mh

SWITCH_STEP = 1e-2  # scaled arclength from the bifurcation point to the first asymmetric orbit
NULL_RTOL = 1e-4  # the Jacobian's least singular value, relative to its next, at a switching point
MAX_POINTS = 3000
REJOIN_RTOL = 1e-5  # |extrapolated crossing - partner| / partner frequency: the family ends on that symmetry-breaking point
ENDS = dict(mh.FOLLOW_ENDS, crossed="it returned to the symmetric orbits away from every symmetry-breaking point found")


def embed(problem, x):
    """The symmetric orbit as a full balance's: (full problem, coefficients) with orders 0 .. 2H - 1.

    Returns
    -------
    (multiharmonic.Problem, ndarray)
        The problem with ``symmetric=False`` and 2H orders, and the
        coefficients (4H,) [rad]: the odd orders' from x, the others zero.
    """
    full = replace(problem, harmonics=2 * problem.harmonics, symmetric=False)
    z = np.zeros(4 * problem.harmonics)
    odd = 2 * problem.orders
    z[odd], z[odd + 1] = x[0::2], x[1::2]
    return full, z


def even_part(problem, x):
    """The even orders' coefficients (the mean's included) of a full balance's x.

    Returns
    -------
    ndarray
        Zero for a half-wave symmetric orbit.
    """
    pairs = np.asarray(x).reshape(-1, 2)
    return pairs[problem.orders % 2 == 0].ravel()


def switch(problem, x, omega):
    """The first asymmetric orbit from the symmetry-breaking point (x, omega), or an error.

    Returns
    -------
    (multiharmonic._Continuation, (ndarray, ndarray, int), float)
        The full balance's continuation, the first point (scaled y, unit
        tangent, H) and the ratio of the Jacobian's two least singular
        values at the point.

    Raises
    ------
    RuntimeError
        Where the full Jacobian is regular at the point (no symmetry
        breaking), or its null vector is not in the even orders, or the
        corrector does not converge from it.
    """
    full, z = embed(problem, x)
    _, R_x, _ = mh.residual(full, z, omega)
    _, s, Vt = np.linalg.svd(R_x)
    ratio = float(s[-1] / s[-2])  # the null direction against the next: the largest grows with the orders' J k^2 omega^2
    phi = Vt[-1]
    if ratio > NULL_RTOL or np.linalg.norm(even_part(full, phi)) < 1 - NULL_RTOL:
        raise RuntimeError(f"no even null vector at {omega / (2 * np.pi):.6g} Hz (singular value ratio {ratio:.3g})")
    cont = mh._Continuation(full)
    arc = cont.arc(full.harmonics)
    y_b = np.concatenate([z / full.x_ref, [omega / full.omega_ref]])
    t0 = np.concatenate([phi, [0.0]])
    step = SWITCH_STEP
    while step >= mh.STEP_MIN:
        y1, _ = arc.correct(y_b + step * t0, t0)
        if y1 is not None and np.linalg.norm(even_part(full, y1[:-1])) > step / 2:
            return cont, (y1, arc.tangent(y1, t0), full.harmonics), ratio
        step /= 2
    raise RuntimeError(f"the corrector did not leave the symmetric orbit at {omega / (2 * np.pi):.6g} Hz")


def _even_sign(full):
    """event(y, y_ref) of multiharmonic.follow: the even parts' product, negative once the family crosses the symmetric orbits."""

    def event(y, y_ref):
        n = min(y.size, y_ref.size) - 1
        p = replace(full, harmonics=n // 2)
        return float(even_part(p, y[:n]) @ even_part(p, y_ref[:n]))

    return event


def family(problem, x, omega, omega_range, theta_limit, partners=()):
    """The asymmetric family born at the symmetry-breaking point (x, omega).

    Where it returns to the symmetric orbits, the crossing's frequency is
    extrapolated from its last two points on the pitchfork's parabola
    (omega - omega_c proportional to the even part squared), and the
    family ends on the partner symmetry-breaking point nearest it (within
    REJOIN_RTOL), whose orbit is its last row; "crossed" where none is.

    Parameters
    ----------
    omega_range : (float, float)
        Frequency range [rad/s].
    theta_limit : float
        The torque-peak deflection [rad]: the family ends there.
    partners : sequence of (Problem, ndarray, float)
        The other symmetry-breaking points of the same amplitude, as
        (problem, x, omega).

    Returns
    -------
    dict
        ``omega`` [rad/s], ``coefficients`` (n, 2 H_max) [rad] (orders
        0 .. H_max - 1), ``harmonics`` and ``point`` ("symmetry_breaking"
        at the ends on the symmetric orbits, "jump_down"/"jump_up" at a
        fold, "" otherwise) per point, in order from the bifurcation point
        (the first row); ``problem`` (the full balance at H_max), ``end`` (a
        multiharmonic.FOLLOW_ENDS key), ``null_ratio`` (the switching
        point's two least singular values' ratio), and for a rejoined
        family ``partner`` (its index in ``partners``) and ``rejoin_gap``
        (the extrapolated crossing's distance from it [rad/s]).
    """
    cont, start, ratio = switch(problem, x, omega)
    full = cont.base
    points, end = mh.follow(cont, start, omega_range, MAX_POINTS, event=_even_sign(full), theta_limit=theta_limit)
    rows = [(embed(problem, x)[1], omega, full.harmonics, "symmetry_breaking")]
    rows += [(p[0][:-1] * full.x_ref, p[0][-1] * full.omega_ref, p[2], p[3]) for p in points]
    out = dict(end=end, null_ratio=ratio, partner=None, rejoin_gap=np.nan)
    if end == "rejoined":
        w_c = _crossing(full, rows[-2], rows[-1])
        gaps = [abs(w - w_c) for _, _, w in partners]
        k = int(np.argmin(gaps)) if gaps else None
        if k is None or gaps[k] > REJOIN_RTOL * partners[k][2]:
            out.update(end="crossed", rejoin_gap=min(gaps, default=np.nan))
        else:
            p_k, x_k, w_k = partners[k]
            rows.append((embed(p_k, x_k)[1], w_k, 2 * p_k.harmonics, "symmetry_breaking"))
            out.update(partner=k, rejoin_gap=gaps[k])
    H_max = max(r[2] for r in rows)
    X = np.zeros((len(rows), 2 * H_max))
    for i, r in enumerate(rows):
        X[i, : r[0].size] = r[0]
    return dict(
        out,
        omega=np.array([r[1] for r in rows]),
        coefficients=X,
        harmonics=np.array([r[2] for r in rows], dtype=int),
        point=np.array([r[3] for r in rows]),
        problem=replace(full, harmonics=H_max),
    )


def _crossing(full, a, b):
    """omega [rad/s] where the family through rows a, b (x, omega, H, .) meets the symmetric orbits.

    On the pitchfork's parabola omega = omega_c + c |e|^2, from the even parts e of the two rows.
    """
    ea = np.linalg.norm(even_part(replace(full, harmonics=a[2]), a[0][: 2 * a[2]])) ** 2
    eb = np.linalg.norm(even_part(replace(full, harmonics=b[2]), b[0][: 2 * b[2]])) ** 2
    return b[1] - (b[1] - a[1]) * eb / (eb - ea) if eb != ea else b[1]


def mean_deflection(X):
    """The orbit's mean deflection a_0 [rad] (the asymmetry), per row of a full balance's X."""
    return np.atleast_2d(X)[:, 0]
