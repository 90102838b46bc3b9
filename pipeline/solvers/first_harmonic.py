"""First-harmonic balance: the DF's own steady-state frequency response.

Beyond the paper. The paper fixes the DF amplitude A from the static torque
(eq. nr); here A is whatever the steady state makes it. With
theta = A sin(omega t - phi) in J theta'' + D theta' + tau(theta) =
A_tau sin(omega t) and tau replaced by its describing function N(A) theta
(eq. df), the first harmonic balances when

    A (N(A) - J omega^2) = A_tau cos(phi),    A D omega = A_tau sin(phi),

that is A |N(A) - J omega^2 + i D omega| = A_tau. Over a band of omega this
has three roots A for a hardening spring: the response is multi-valued.

The phase lag phi in (0, pi) parametrises the whole curve, folds included:
eliminating omega = A_tau sin(phi) / (D A) leaves

    h(A) = T(A) - A_tau cos(phi) - J A_tau^2 sin^2(phi) / (D^2 A) = 0,

T(A) = N(A) A the first-harmonic torque amplitude. If T increases with A,
h increases too (the last term rises from -inf), so each phi has exactly one
root: no turning point in phi, where omega and A both turn. Folds are the
zeros of d omega/d phi. The curve runs from omega -> 0 (phi -> 0, the static
deflection) to omega -> inf (phi -> pi, A -> 0).

Stability is that of the averaged (slow-flow) equations of
theta = u cos(omega t) + v sin(omega t): their Jacobian has trace -2 D/J < 0
everywhere, so a branch point is stable iff its determinant
(J omega)^-2 [P^2 + P A N'(A) + (D omega)^2], P = N(A) - J omega^2, is > 0;
it vanishes exactly at the folds (saddle-nodes). The folds as curves in
torque amplitude are pipeline.solvers.df_fold_curves'.

Shared parameters
-----------------
law : DFLaw
    The DF N(A) [N m/rad] whose balance is solved (pipeline.model.describing_function: ``df_law``, ``linear_law``).
J, D : float
    Actuator inertia [kg m^2] and damping [N m s/rad].
A_tau : float
    Input torque amplitude [N m].
A : array_like
    DF (deflection) amplitude [rad].
omega : float or array_like
    Input frequency [rad/s].
phi : array_like
    Phase lag of theta behind the input [rad], in (0, pi).
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from pipeline.model.increasing_root import increasing_root
from pipeline.solvers.roots import bracketed_root

PHASE_POINTS = 1201  # samples of phi in (0, pi) that bracket the folds
END_POINTS = 24  # extra phases towards each end (phase_grid)
FOLD_XTOL = 1e-15  # brentq's absolute tolerance on phi at a fold [rad]


def amplitude_at_phase(law, J, D, A_tau, phi, A_start=None):
    """Deflection amplitude A [rad] of the balance at phase lag phi.

    The root is bracketed from the law alone, so any start converges to it;
    a start near the root (``A_start``: a neighbouring phase's) only saves
    the bisections that a start at the bracket's geometric mean needs.

    Parameters
    ----------
    law : DFLaw
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    A_tau : float
        Input torque amplitude [N m].
    phi : array_like
        Phase lag of theta behind the input [rad], in (0, pi).
    A_start : array_like, optional
        First iterate of each root [rad], the shape of phi; clipped into
        the bracket, NaN for its geometric mean.

    Returns
    -------
    A : ndarray
        NaN where the root lies above law.A_max.
    """
    phi = np.asarray(phi, dtype=float)
    start = (
        np.full(phi.shape, np.nan) if A_start is None else np.broadcast_to(np.asarray(A_start, dtype=float), phi.shape)
    )
    c = A_tau * np.cos(phi)
    d = J * (A_tau * np.sin(phi) / D) ** 2

    def h(A, c, d):
        return law.N(A) * A - c - d / A

    if np.isfinite(law.A_max):
        hi = np.full(phi.shape, law.A_max)
    else:  # double until the root is bracketed
        hi = np.ones(phi.shape)
        while np.any(short := h(hi, c, d) < 0):
            hi = np.where(short, 2 * hi, hi)
    inside = h(hi, c, d) >= 0  # otherwise the root is past the static range
    c, d, hi, start = c[inside], d[inside], hi[inside], start[inside]
    # T <= T(hi) below hi, so h < 0 below d / (T(hi) - c): a lower bracket
    lo = d / (law.N(hi) * hi - c)
    x0 = np.where(np.isfinite(start), np.clip(start, lo, hi), np.sqrt(lo * hi))
    A = np.full(phi.shape, np.nan)
    A[inside] = increasing_root(lambda x, i: h(x, c[i], d[i]), lambda x, i: law.slope(x) + d[i] / x**2, lo, hi, x0)
    return A


def _amplitudes_along(law, J, D, A_tau, phi, stride=16):
    """amplitude_at_phase over increasing phases, each root started from its neighbours'.

    Every ``stride``-th phase is solved from its bracket alone; the phases
    between start from the log-linear interpolation of those roots, which
    A(phi), smooth along the curve, makes a close first iterate.
    """
    coarse = np.unique(np.r_[np.arange(0, phi.size, stride), phi.size - 1]) if phi.size else np.arange(0)
    A_coarse = amplitude_at_phase(law, J, D, A_tau, phi[coarse])
    known = np.isfinite(A_coarse)
    rest = np.ones(phi.size, dtype=bool)
    rest[coarse] = False
    start = np.exp(np.interp(phi[rest], phi[coarse][known], np.log(A_coarse[known]))) if known.sum() >= 2 else None
    A = np.empty(phi.size)
    A[coarse], A[rest] = A_coarse, amplitude_at_phase(law, J, D, A_tau, phi[rest], start)
    return A


def frequency(J, D, A_tau, A, phi):
    """omega [rad/s] = A_tau sin(phi) / (D A): the balance's quadrature part.

    Returns
    -------
    ndarray
        omega [rad/s] of each (A, phi).
    """
    return A_tau * np.sin(phi) / (D * A)


def gain(law, A_tau, A):
    """First-harmonic gain N(A) A / A_tau of the transmitted torque.

    Returns
    -------
    ndarray
        The gain, dimensionless, the shape of ``A``.
    """
    return law.N(A) * A / A_tau


def residual(law, J, D, A_tau, A, omega):
    """Relative residual A |N(A) - J omega^2 + i D omega| / A_tau - 1.

    Returns
    -------
    ndarray
        The relative residual, 0 on the balance.
    """
    return A * np.abs(law.N(A) - J * omega**2 + 1j * D * omega) / A_tau - 1


def stability_determinant(law, J, D, A, omega):
    """Slow-flow Jacobian determinant times (J omega)^2 [(N m/rad)^2].

    P^2 + P A N'(A) + (D omega)^2 with P = N - J omega^2 and
    A N'(A) = T'(A) - N(A); > 0 stable (the trace is -2 D/J), < 0 a saddle.

    Returns
    -------
    ndarray
        > 0 where the branch is stable, 0 at a fold.
    """
    N = law.N(A)
    P = N - J * omega**2
    return P**2 + P * (law.slope(A) - N) + (D * omega) ** 2


def domega_dphi(law, J, D, A_tau, phi, A=None):
    """d omega / d phi along the response curve, by implicit differentiation of h: zero at a fold.

    Parameters
    ----------
    A : ndarray, optional
        The curve's amplitudes at phi, where known (else found again).

    Returns
    -------
    ndarray
        d omega / d phi [rad/s per rad], phi's shape.
    """
    A = amplitude_at_phase(law, J, D, A_tau, phi) if A is None else A
    s, c = np.sin(phi), np.cos(phi)
    k = J * A_tau**2 / D**2
    h_A = law.slope(A) + k * s**2 / A**2
    h_phi = A_tau * s - 2 * k * s * c / A
    A_phi = -h_phi / h_A
    return (A_tau / D) * (c / A - s * A_phi / A**2)


@dataclass(frozen=True)
class Fold:
    """A saddle-node of the balance: where d omega / d A = 0.

    ``kind`` is "jump_down" at a local maximum of omega along the curve (the
    resonant branch ends: an up-sweep falls off it) and "jump_up" at a local
    minimum (the non-resonant branch ends: a down-sweep jumps up).
    """

    kind: str
    phi: float
    A: float
    omega: float
    gain: float


@dataclass(frozen=True)
class RangeLimit:
    """Where the balance meets the end of the static range, A = A_max.

    Past it the root A of h lies beyond the NSEE's torque peak, where T(A)
    need not increase and the deflection would carry the bars over their
    peak: the curve is cut there. ``kind`` is "leaves" where A rises through
    A_max as phi increases, "returns" where it falls back.
    """

    kind: str
    phi: float
    A: float
    omega: float
    gain: float


def phase_grid(points):
    """Phases in (0, pi): ``points`` evenly, plus geometric runs to 1e-6 of each end.

    omega -> 0 as phi -> 0 and omega -> inf as phi -> pi only in proportion
    to phi and pi - phi, so the ends need finer phases than the middle.

    Parameters
    ----------
    points : int
        How many evenly spaced phases.

    Returns
    -------
    ndarray
        Increasing phases [rad] in (0, pi).
    """
    even = np.linspace(0.0, np.pi, points + 2)[1:-1]
    ends = np.geomspace(1e-6, even[0], END_POINTS, endpoint=False)
    return np.concatenate([ends, even, np.pi - ends[::-1]])


def response_curve(law, J, D, A_tau, phi=None):
    """The balance over phi, with its stability, folds and range limits.

    Returns
    -------
    curve : dict of ndarray
        phi [rad], A [rad], omega [rad/s], gain (first harmonic, linear),
        stable (bool), residual (relative), piece (int: which run of the
        curve inside the static range), ordered by phi; points where A
        leaves the static range are dropped.
    folds : list of Fold
        Ordered by phi, each inside one piece; empty for a single-valued
        response.
    limits : list of RangeLimit
        Ordered by phi: where the curve leaves and returns to the static
        range (A = law.A_max); empty when it stays inside.
    """
    if phi is None:
        phi = phase_grid(PHASE_POINTS)
    sampled, ok = _sampled_curve(law, J, D, A_tau, phi)
    limits = [
        _range_limit(law, J, D, A_tau, phi[i], phi[i + 1], "leaves" if ok[i] else "returns")
        for i in np.flatnonzero(ok[:-1] != ok[1:])
    ]
    phi, A, omega, piece = (sampled[k] for k in ("phi", "A", "omega", "piece"))
    curve = dict(
        phi=phi,
        A=A,
        omega=omega,
        gain=gain(law, A_tau, A),
        stable=stability_determinant(law, J, D, A, omega) > 0,
        residual=residual(law, J, D, A_tau, A, omega),
        piece=piece,
    )
    slope = domega_dphi(law, J, D, A_tau, phi, A)
    folds = []
    turns = (np.sign(slope[:-1]) * np.sign(slope[1:]) < 0) & (piece[:-1] == piece[1:])
    for i in np.flatnonzero(turns):
        p = bracketed_root(
            lambda x: float(
                domega_dphi(
                    law,
                    J,
                    D,
                    A_tau,
                    np.array([x]),
                    _amplitude_between(law, J, D, A_tau, x, phi[i : i + 2], A[i : i + 2]),
                )[0]
            ),
            phi[i],
            phi[i + 1],
            FOLD_XTOL,
        )
        if p is None:  # the root leaves the static range between the samples: two pieces there, not a fold
            continue
        a = float(_amplitude_between(law, J, D, A_tau, p, phi[i : i + 2], A[i : i + 2])[0])
        w = float(frequency(J, D, A_tau, a, p))
        kind = "jump_down" if slope[i] > 0 else "jump_up"
        folds.append(Fold(kind, p, a, w, float(gain(law, A_tau, np.array([a]))[0])))
    return curve, folds, limits


def _sampled_curve(law, J, D, A_tau, phi):
    """({phi, A, omega, piece} at the phases inside the static range, which of ``phi`` those are): response_curve's samples alone."""
    A = _amplitudes_along(law, J, D, A_tau, phi)
    ok = np.isfinite(A)
    piece = np.cumsum(np.concatenate([[0], ok[1:] & ~ok[:-1]]))[ok]
    piece -= piece[0] if piece.size else 0
    return dict(phi=phi[ok], A=A[ok], omega=frequency(J, D, A_tau, A[ok], phi[ok]), piece=piece), ok


def _amplitude_between(law, J, D, A_tau, phi, phis, As):
    """amplitude_at_phase at one phase between two of the curve's, (phis, As), started from their interpolation."""
    return amplitude_at_phase(law, J, D, A_tau, np.array([phi]), np.exp(np.interp([phi], phis, np.log(As))))


def _range_limit(law, J, D, A_tau, phi_a, phi_b, kind):
    """The phase between phi_a and phi_b where the root of h is A_max.

    h(A_max) >= 0 exactly where the root lies inside the range, so the
    limit is the zero of phi -> h(A_max; phi), bracketed by the two phases.
    """
    T_max = float(law.N(np.array([law.A_max]))[0]) * law.A_max

    def h_at_limit(p):
        return T_max - A_tau * np.cos(p) - J * (A_tau * np.sin(p) / D) ** 2 / law.A_max

    p = brentq(h_at_limit, phi_a, phi_b, xtol=FOLD_XTOL)
    w = float(frequency(J, D, A_tau, law.A_max, p))
    return RangeLimit(kind, p, law.A_max, w, T_max / A_tau)


def zero_db_point(law, J, D, A_tau):
    """(phi_0, A_T, omega_0): where the balance's gain N(A) A / A_tau is 1.

    The gain is 1 where T(A) = A_tau, i.e. A = A_T; putting T(A_T) = A_tau
    into h(A_T) = 0 leaves (1 - cos phi) (1 - k (1 + cos phi)) = 0 with
    k = J A_tau / (D^2 A_T): besides the static limit phi = 0, exactly one
    point, cos phi_0 = 1/k - 1, omega_0 = A_tau sin(phi_0) / (D A_T), where
    (N(A_T) - J omega^2)^2 + (D omega)^2 = N(A_T)^2. The gain is above 1 for
    phi < phi_0 and below it beyond. None if k < 1/2 (no crossing: too
    damped to rise above 0 dB and fall back, the gain falls from 1 at once),
    or if T(A_max) < A_tau (gain 1 needs a deflection past the static range).

    Returns
    -------
    (float, float, float)
        phi_0 [rad], A_T [rad] and omega_0 [rad/s]; NaN where the gain never reaches 1.
    """
    hi = law.A_max if np.isfinite(law.A_max) else 1.0
    while not np.isfinite(law.A_max) and law.N(np.array([hi]))[0] * hi < A_tau:
        hi *= 2
    if law.N(np.array([hi]))[0] * hi < A_tau:
        return None
    A_T = float(
        increasing_root(
            lambda x, i: law.N(x) * x - A_tau,
            lambda x, i: law.slope(x),
            np.array([0.0]),
            np.array([hi]),
            np.array([0.5 * hi]),
        )[0]
    )
    k = J * A_tau / (D**2 * A_T)
    if k < 0.5:
        return None
    phi_0 = float(np.arccos(1 / k - 1))
    return phi_0, A_T, float(frequency(J, D, A_tau, A_T, phi_0))


def bandwidths(law, J, D, A_tau, phase_points=401):
    """(guaranteed, best case) 0 dB bandwidth [rad/s] of the balance.

    guaranteed: the lowest frequency of a stable steady state with gain
    below 1 (below it every stable state transmits at least A_tau); best
    case: the highest frequency of a stable state with gain of at least 1.
    Gain < 1 is phi > phi_0 (zero_db_point), and along a stable run omega
    increases with phi, so each bound sits at phi_0 itself or at a fold:
    guaranteed is omega_0 if phi_0 is stable, else the first jump-up fold
    beyond it; best case likewise with the last jump-down fold before it.
    Exact up to the folds' Brent tolerance; NaN where there is none.

    Parameters
    ----------
    phase_points : int, optional
        Phases the branch is sampled at.

    Returns
    -------
    ((float, str), (float, str))
        (guaranteed, status) and (best case, status), each [rad/s] or NaN with a status as in results/bandwidth.csv.
    """
    point = zero_db_point(law, J, D, A_tau)
    if point is None:
        return np.nan, np.nan
    phi_0, A_T, omega_0 = point
    stable_0 = stability_determinant(law, J, D, np.array([A_T]), np.array([omega_0]))[0] > 0
    if stable_0:
        return omega_0, omega_0
    _, folds, _ = response_curve(law, J, D, A_tau, phase_grid(phase_points))
    up = [f.omega for f in folds if f.kind == "jump_up" and f.phi > phi_0]
    down = [f.omega for f in folds if f.kind == "jump_down" and f.phi < phi_0]
    return (min(up) if up else np.nan), (max(down) if down else np.nan)


def point_at_frequency(law, J, D, A_tau, omega, branch="low", phase_points=201):
    """(A, phi) of the balance at omega on the branch a slow sweep would be on.

    ``"low"``: the first crossing of omega along phi, on the branch
    connected to omega -> 0 (where an up-sweep comes from); ``"high"``: the
    last, connected to omega -> inf (a down-sweep's). The crossings are
    bracketed on ``phase_points`` phases and refined by Brent's method.

    Raises
    ------
    ValueError
        If that branch does not reach omega inside the static range (it
        leaves the range first, or starts outside it).

    Parameters
    ----------
    branch : {"low", "high"}
        The branch below or above the hysteresis band: the one a sweep up or down is on.
    phase_points : int, optional
        Phases the branch is sampled at.

    Returns
    -------
    (float, float)
        A [rad] and phi [rad].
    """
    grid = phase_grid(phase_points)
    curve, _ = _sampled_curve(law, J, D, A_tau, grid)  # its folds and range limits are not needed here
    # the piece that holds the end of the curve the branch is connected to
    end = 0 if branch == "low" else -1
    connected = curve["phi"].size and curve["phi"][end] == grid[end]
    on = curve["piece"] == (curve["piece"][end] if connected else -1)
    phis, above = curve["phi"][on], curve["omega"][on] > omega
    crossings = np.flatnonzero(above[:-1] != above[1:])
    if not crossings.size:
        raise ValueError(
            f"the {branch}-frequency branch of the balance at A_tau = {A_tau!r} N m does not reach omega = {omega!r} rad/s within A <= {law.A_max!r} rad"
        )
    i = crossings[0] if branch == "low" else crossings[-1]
    As = curve["A"][on][i : i + 2]
    phi = phase_at_frequency(law, J, D, A_tau, omega, phis[i], phis[i + 1], As)
    if phi is None:
        raise ValueError(
            f"the {branch}-frequency branch of the balance at A_tau = {A_tau!r} N m leaves A <= {law.A_max!r} rad between the phases that bracket omega = {omega!r} rad/s"
        )
    return float(_amplitude_between(law, J, D, A_tau, phi, phis[i : i + 2], As)[0]), phi


def phase_at_frequency(law, J, D, A_tau, omega, phi_a, phi_b, A_ab=None):
    """The phase between phi_a and phi_b at which the balance is at omega (Brent).

    Parameters
    ----------
    phi_a, phi_b : float
        A bracket [rad] of the phase.
    A_ab : (float, float), optional
        The balance's amplitudes [rad] at phi_a and phi_b: each evaluation
        starts its root from their interpolation.

    Returns
    -------
    float or None
        phi [rad]; None where the balance leaves the static range inside
        the bracket, so that omega has no root Brent can trust there.
    """

    def gap(phi):
        if A_ab is None:
            A = amplitude_at_phase(law, J, D, A_tau, np.array([phi]))
        else:
            A = _amplitude_between(law, J, D, A_tau, phi, np.array([phi_a, phi_b]), np.asarray(A_ab, dtype=float))
        return float(frequency(J, D, A_tau, A, phi)[0]) - omega

    return bracketed_root(gap, phi_a, phi_b, FOLD_XTOL)
