"""The DF balance's folds as curves in torque amplitude, in closed form.

Beyond the paper. At each deflection amplitude A the first-harmonic balance
(pipeline.solvers.first_harmonic) has two folds, the roots of a quadratic
(``fold_roots``); over a grid of A they trace the jump-down and jump-up
fold curves, which meet at the cusp where hysteresis begins (``fold_curve``,
``cusps``). ``folds_at`` reads one torque amplitude's two folds off them.
The multi-harmonic balance's fold curves are continued numerically
(pipeline.solvers.two_parameter).

Shared parameters
-----------------
law : DFLaw
    The DF N(A) [N m/rad] whose balance is solved (pipeline.model.describing_function.df_law).
J, D : float
    Actuator inertia [kg m^2] and damping [N m s/rad].
A : array_like
    DF (deflection) amplitude [rad].
A_grid : ndarray
    Increasing deflection amplitudes [rad] that sample a fold curve.
"""

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from pipeline.solvers.first_harmonic import FOLD_XTOL
from pipeline.solvers.roots import bracketed_root


def fold_roots(law, J, D, A):
    """The two folds of the balance through each deflection amplitude A.

    At fixed omega the balance is G(A) = A^2 (P^2 + (D omega)^2) = A_tau^2,
    P = N(A) - J omega^2; a fold (saddle-node) is dG/dA = 0, that is the
    stability determinant P^2 + P A N'(A) + (D omega)^2 = 0. Putting
    omega^2 = (N - P) / J leaves a quadratic in P,

        P^2 + b P + D^2 N / J = 0,    b = A N'(A) - D^2 / J,

    so each A carries two folds, P = (-b +- sqrt(b^2 - 4 D^2 N / J)) / 2
    ("plus", "minus"), at omega^2 = (N - P) / J and A_tau = A sqrt(P^2 +
    (D omega)^2), of two different A_tau. Where the discriminant is
    negative, or omega^2 <= 0, that root is no fold (NaN).

    Parameters
    ----------
    A : ndarray
        Deflection amplitudes [rad], within law.A_max.

    Returns
    -------
    dict of ndarray
        ``plus_omega``, ``plus_A_tau``, ``minus_omega``, ``minus_A_tau``
        [rad/s, N m], and ``discriminant`` [(N m/rad)^2].
    """
    A = np.asarray(A, dtype=float)
    N = law.N(A)
    b = law.slope(A) - N - D**2 / J  # A N'(A) = T'(A) - N(A)
    disc = b**2 - 4 * D**2 * N / J
    # a discriminant within rounding of 0 is 0: the junction of the roots, not a gap
    root = np.sqrt(np.where(disc >= -64 * np.finfo(float).eps * b**2, np.maximum(disc, 0.0), np.nan))
    out = dict(discriminant=disc)
    for name, P in (("plus", (-b + root) / 2), ("minus", (-b - root) / 2)):
        w2 = (N - P) / J
        omega = np.sqrt(np.where(w2 > 0, w2, np.nan))
        out[f"{name}_omega"] = omega
        out[f"{name}_A_tau"] = A * np.sqrt(P**2 + (D * omega) ** 2)
    return out


def fold_curve(law, J, D, A_grid):
    """The balance's fold curve in the (A_tau, omega) plane, in order along it, with its cusps.

    The two roots of fold_roots join where the discriminant vanishes: the
    resonance's curve runs along the "minus" root down to that junction and
    back up along the "plus" one, each over its contiguous run of folds from
    their first common A (further pieces, near the torque peak, are left
    out). A cusp is where A_tau turns along it (two folds of one A_tau
    meet: hysteresis begins at a minimum, ends at a maximum). The main
    cusp, of least A_tau, is where the resonance's hysteresis begins: after
    it along the curve lie its jump-down folds, before it its jump-up ones,
    and the kinds alternate at every further cusp.
    tests/test_steady_state_map.py holds them to response_curve's folds.

    Returns
    -------
    dict
        ``A`` [rad], ``omega`` [rad/s], ``A_tau`` [N m], ``kind``
        ("jump_down", "jump_up", "cusp") and ``root`` (fold_roots' "plus"
        or "minus", or "junction" where they meet) along the curve, cusps inserted where refined; empty
        arrays where no A carries a fold.
    """
    A = _with_hidden_gaps(law, J, D, np.asarray(A_grid, dtype=float))
    roots = fold_roots(law, J, D, A)
    finite = {k: np.isfinite(roots[f"{k}_A_tau"]) for k in ("minus", "plus")}
    junction = _junction(law, J, D, A, finite["minus"] & finite["plus"])
    # the resonance's piece: each root's contiguous run of folds up from their first common A
    both = np.flatnonzero(finite["minus"] & finite["plus"])
    minus, plus = (np.zeros(A.size, dtype=bool) for _ in range(2))
    for run, ok in ((minus, finite["minus"]), (plus, finite["plus"])):
        if both.size:
            end = both[0] + (np.argmin(ok[both[0] :]) if not ok[both[0] :].all() else ok.size - both[0])
            run[both[0] : end] = True
    a = np.concatenate([A[minus][::-1], junction[:1], A[plus]])
    side = np.concatenate(
        [np.full(minus.sum(), "minus"), np.full(junction[:1].size, "junction"), np.full(plus.sum(), "plus")]
    )
    A_tau = np.concatenate([roots["minus_A_tau"][minus][::-1], junction[1:2], roots["plus_A_tau"][plus]])
    omega = np.concatenate([roots["minus_omega"][minus][::-1], junction[2:], roots["plus_omega"][plus]])
    if a.size < 3:
        return dict(A=a, omega=omega, A_tau=A_tau, kind=np.full(a.size, "jump_down"), root=side)
    turns = [
        i
        for i in range(1, a.size - 1)
        if (A_tau[i] - A_tau[i - 1]) * (A_tau[i + 1] - A_tau[i]) < 0 and side[i - 1] == side[i + 1]
    ]
    refined = [_refine_cusp(law, J, D, side[i], *sorted((a[i - 1], a[i + 1])), A_tau[i] < A_tau[i - 1]) for i in turns]
    # a cusp that cannot be refined stays at its sample
    cusp_points = [(a[i], A_tau[i], omega[i]) if np.isnan(c[0]) else c for i, c in zip(turns, refined)]
    # the main cusp is the least A_tau of any: after it (towards larger A on the "plus" root) the
    # resonance's jump-down folds, before it the jump-up ones; kinds alternate at every further turn
    kinds = np.empty(a.size, dtype=object)
    edges = [0, *turns, a.size]
    main = int(np.argmin([A_tau[i] for i in turns])) + 1 if turns else len(edges) - 2
    for k in range(len(edges) - 1):
        kinds[edges[k] : edges[k + 1]] = "jump_down" if (k - main) % 2 == 0 else "jump_up"
    for i, (ac, tc, wc) in sorted(zip(turns, cusp_points), reverse=True):
        a, A_tau, omega, kinds, side = (
            np.insert(a, i, ac),
            np.insert(A_tau, i, tc),
            np.insert(omega, i, wc),
            np.insert(kinds, i, "cusp"),
            np.insert(side, i, side[i]),
        )
    return dict(A=a, omega=omega, A_tau=A_tau, kind=kinds.astype(str), root=side)


def _with_hidden_gaps(law, J, D, A):
    """A, with a point added inside each gap of the fold roots that lies between two samples.

    The discriminant is smooth in A. Where it dips below 0 between samples
    that are both above it, the roots have a gap that no sample shows, and
    a curve drawn through those samples would join two different pieces of
    it. Each interior local minimum of the sampled discriminant is refined
    (bounded Brent); a negative minimum puts its A into the grid, where the
    roots are NaN and the runs of fold_curve stop. A dip that leaves no
    local minimum among the samples (inside a monotone run of them) is not
    found: the grid must be fine enough to show a gap's neighbourhood.
    """
    disc = fold_roots(law, J, D, A)["discriminant"]
    dips = np.flatnonzero((disc[1:-1] > 0) & (disc[1:-1] <= disc[:-2]) & (disc[1:-1] <= disc[2:])) + 1
    inside = []
    for i in dips:
        m = minimize_scalar(
            lambda x: float(fold_roots(law, J, D, np.array([x]))["discriminant"][0]),
            bounds=(A[i - 1], A[i + 1]),
            method="bounded",
            options={"xatol": 1e-13},
        )
        if m.fun < 0:
            inside.append(m.x)
    return np.sort(np.concatenate([A, inside])) if inside else A


def _junction(law, J, D, A, both):
    """(A, A_tau, omega) where the two roots join (the discriminant's zero below the first A carrying both), or empty."""
    first = np.flatnonzero(both)
    if not first.size or first[0] == 0:
        return np.zeros(0)
    lo, hi = A[first[0] - 1], A[first[0]]
    disc = fold_roots(law, J, D, np.array([lo, hi]))["discriminant"]
    if disc[0] * disc[1] > 0:
        return np.zeros(0)
    x = brentq(lambda x: float(fold_roots(law, J, D, np.array([x]))["discriminant"][0]), lo, hi, xtol=FOLD_XTOL)
    # at the zero itself rounding may leave the discriminant a hair below 0: both roots are -b / 2 there
    r = fold_roots(law, J, D, np.array([x, hi]))
    if not np.isfinite(r["plus_A_tau"][0]):
        return np.zeros(0)
    return np.array([x, r["plus_A_tau"][0], r["plus_omega"][0]])


def _refine_cusp(law, J, D, side, lo, hi, minimum):
    """(A, A_tau, omega) where the ``side`` root's A_tau is least (``minimum``) or greatest between lo and hi: a cusp."""

    def a_tau(x):
        return float(fold_roots(law, J, D, np.array([x]))[f"{side}_A_tau"][0])

    sign = 1.0 if minimum else -1.0
    x = minimize_scalar(lambda x: sign * a_tau(x), bounds=(lo, hi), method="bounded", options={"xatol": 1e-13}).x
    w = float(fold_roots(law, J, D, np.array([x]))[f"{side}_omega"][0])
    if not np.isfinite(a_tau(x) + w):  # the root has a gap between lo and hi (omega^2 <= 0 there): no cusp to refine
        return np.nan, np.nan, np.nan
    return x, a_tau(x), w


def cusps(law, J, D, A_grid):
    """(A [rad], A_tau [N m], omega [rad/s]) of each cusp of the fold curve, in order along it.

    Returns
    -------
    list of (float, float, float)
    """
    c = fold_curve(law, J, D, A_grid)
    return [(c["A"][i], c["A_tau"][i], c["omega"][i]) for i in np.flatnonzero(c["kind"] == "cusp")]


def folds_at(law, J, D, A_tau, curve):
    """(jump-down, jump-up) omega [rad/s] of the resonance's folds at the torque amplitude A_tau.

    On the fold curve's runs either side of its main cusp (in
    fold_curve's order: the jump-up run before it, the jump-down run after),
    interpolated in A_tau and refined by Brent on A; NaN where a run does
    not reach A_tau (below the cusp: no hysteresis).

    Parameters
    ----------
    A_tau : float
        Torque amplitude [N m].
    curve : dict
        The balance's ``fold_curve``, computed once for every A_tau asked.

    Returns
    -------
    (float, float)
        omega [rad/s] of each fold, or NaN.
    """
    c = curve
    at = np.flatnonzero(c["kind"] == "cusp")
    if not at.size:
        return np.nan, np.nan
    i = at[np.argmin(c["A_tau"][at])]  # the main cusp
    out = []
    for run in (np.arange(i, c["A"].size), np.arange(i, -1, -1)):  # jump-down after the cusp, jump-up before it
        nxt = np.flatnonzero(c["kind"][run[1:]] == "cusp")
        run = run[: nxt[0] + 2] if nxt.size else run
        gap = c["A_tau"][run] - A_tau
        cross = np.flatnonzero(np.sign(gap[:-1]) * np.sign(gap[1:]) <= 0)
        out.append(np.nan if not cross.size else _fold_omega_at(law, J, D, A_tau, c, run[cross[0]], run[cross[0] + 1]))
    return tuple(out)


def _fold_omega_at(law, J, D, A_tau, c, i, j):
    """omega of the fold curve at A_tau between its neighbouring points i and j, by Brent on A along their root."""

    def on(side):
        return lambda x: float(fold_roots(law, J, D, np.array([x]))[f"{side}_A_tau"][0]) - A_tau

    # a step to the junction lies on the other point's root (both roots meet there)
    side = c["root"][j] if c["root"][i] == "junction" else c["root"][i]
    x = bracketed_root(on(side), *sorted((c["A"][i], c["A"][j])), FOLD_XTOL)
    if x is None:  # the root does not reach A_tau between the points, or has a gap there
        return np.nan
    return float(fold_roots(law, J, D, np.array([x]))[f"{side}_omega"][0])
