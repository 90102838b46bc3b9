"""What the actuator can deliver at one frequency, open loop, within its drive's limits.

Beyond the paper. At a fixed input frequency omega the steady states of

    J theta'' + D theta' + tau_ns(theta) = A_tau sin(omega t)

(eq. tns) form one curve in (orbit, A_tau): the multi-harmonic balance of
pipeline.solvers.harmonic_balance with A_tau, not omega, as the parameter.
``amplitude_arc`` follows it from rest (A_tau -> 0, the linear response of
k_ns(0)) by pseudo-arclength (pipeline.solvers.arclength), so it passes
the folds where a stiffening spring's response jumps. An orbit is stable
where both its Floquet multipliers lie inside the unit circle
(pipeline.solvers.floquet): the saddles between two folds are not, nor an
orbit past a symmetry-breaking or period-doubling point (whose own
families this arc does not follow; results/asymmetric_ranges.csv and
subharmonic_ranges.csv say where they occur).

At each orbit the drive applies tau_act = A_tau sin(omega t) at the speed
theta'(t); ``pipeline.model.motor.Motor.usage`` is the share of each limit
it uses. The output torque is the orbit's peak |tau_ns(theta(t))| on the
locked output. ``deliverable`` reduces an arc to the two figures a
designer reads (``guaranteed``: the largest output over input amplitudes
at which every stable steady state stays within the limits, the least of
them counted; ``best_case``: the largest output of any stable steady state
within them), each located to the balance's tolerance where a limit binds.
``linear_deliverable`` is the same for the linear spring k_ns(0), in
closed form.

Its parameters (problem, x, omega) are pipeline.solvers.harmonic_balance's.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from pipeline.model import budget
from pipeline.model.motor import LIMITS, periodic_peak
from pipeline.solvers import arclength, first_harmonic
from pipeline.solvers.floquet import floquet_multipliers
from pipeline.solvers.harmonic_balance import (
    HB_RTOL,
    MAX_HARMONICS,
    MIN_HARMONICS,
    NEWTON_MAX_ITER,
    NEWTON_TOL,
    RESIDUAL_TOL,
    Problem,
    law_samples,
    omitted_harmonic,
    residual,
    solve_fixed_frequency,
    time_samples,
)

STEP_INITIAL, STEP_MIN, STEP_MAX = 2e-2, 1e-6, 5e-2  # arclength steps, scaled units
# a step whose tangent turns by more than this [rad] is taken again at half the length: a small
# fold pair is not stepped over
MAX_TURN = 0.3
FOLD_SLOPE = 0.1  # a tangent's A_tau component below this: near a fold (_recorrected)
STABILITY_STRIDE = 4  # orbits between Floquet evaluations along an arc (_stable)
EDGE_PASSES = 3  # rounds of refining the edges near the figures (deliverable)
JOIN_DISTANCE = 1e-3  # scaled distance at which the resonant piece has met the first
START_SHARE = 1e-3  # the arc starts at this share of its largest A_tau, on the linear response
MAX_POINTS = budget.ARC_POINTS  # per piece
MEASURE_SAMPLES = 64  # time samples per period of an orbit's measures, per kept order: its peaks to about 1e-5
END_STATUSES = {
    "amplitude_end": "the arc reached its largest input amplitude",
    "amplitude_start": "the arc came down to its smallest input amplitude",
    "joined": "the resonant piece met the piece from rest",
    "torque_peak": "the deflection reached the NSEE's torque-peak deflection, where its static range ends",
    "stalled": "the continuation stalled (its arclength step fell below the minimum)",
    "max_points": "the arc used its MAX_POINTS points",
    "not_started": "the balance did not converge at the arc's first input amplitude",
}


# What keeps a figure from going higher, besides a limit of pipeline.model.motor.LIMITS and END_STATUSES.
BOUNDS = {
    "peak_torque": "the drive's peak torque",
    "rms_torque": "the drive's continuous (RMS) torque",
    "speed": "the drive's speed limit",
    "coexisting": "at a larger input a coexisting steady state breaks a limit (the guaranteed figure counts the least)",
    "fold": "the steady state folds: past it the response jumps to a state that breaks a limit or delivers less",
    "unstable": "the steady state loses stability (a symmetry-breaking or period-doubling point; the families beyond are not followed here)",
    "interior": "the output peaks inside the input range: more input delivers less",
    "no_stable_state": "no stable steady state of the arc is within the limits",
}


@dataclass(frozen=True)
class AmplitudeArc:
    """Steady states at one frequency against the input amplitude, from rest.

    Attributes
    ----------
    omega : float
        Input frequency [rad/s].
    A_tau : ndarray (n,)
        Input torque amplitude [N m] of each orbit.
    X : ndarray (n, 2H)
        Each orbit's coefficients at the arc's final H.
    harmonics : int
        That H.
    stable : ndarray of bool (n,)
        Both Floquet multipliers inside the unit circle.
    folds : ndarray (m,)
        A_tau [N m] of each fold, in arc order.
    ends : tuple of str
        How each piece ended (END_STATUSES).
    piece : ndarray of int (n,)
        0 for the piece from rest, 1 for the resonant piece.
    """

    omega: float
    A_tau: np.ndarray
    X: np.ndarray
    harmonics: int
    stable: np.ndarray
    folds: np.ndarray
    ends: tuple
    piece: np.ndarray
    refined: frozenset = frozenset()  # rows before which an edge has been solved for (deliverable's passes)

    @property
    def end(self):
        """How the piece from rest ended."""
        return self.ends[0]


def problem(nsee, J, D, A, harmonics, omega):
    """The harmonic balance's Problem at input amplitude A [N m] and frequency omega [rad/s]."""
    return Problem(nsee=nsee, J=J, D=D, A_tau=A, harmonics=harmonics, x_ref=1.0, omega_ref=omega)


def _padded(x, harmonics):
    out = np.zeros(2 * harmonics)
    out[: x.size] = x[: 2 * harmonics]
    return out


class _System:
    """The balance at fixed omega in scaled y = (x / x_ref, A_tau / A_ref): residual over A_ref."""

    def __init__(self, nsee, J, D, omega, A_ref, x_ref, harmonics):
        self.args = (nsee, J, D)
        self.omega, self.A_ref, self.x_ref, self.harmonics = omega, A_ref, x_ref, harmonics

    def problem(self, A):
        return problem(*self.args, A, self.harmonics, self.omega)

    def __call__(self, y):
        p = self.problem(y[-1] * self.A_ref)
        R, R_x, _ = residual(p, y[:-1] * self.x_ref, self.omega)
        dA = np.zeros(R.size)
        dA[p.forcing_index] = -self.A_ref  # R = G(x) - A_tau e_forcing
        return R / self.A_ref, np.hstack([R_x * self.x_ref, dA[:, None]]) / self.A_ref

    def orbit(self, y):
        return y[:-1] * self.x_ref, y[-1] * self.A_ref


def amplitude_arc(nsee, J, D, omega, A_max, theta_limit, law=None):
    """The steady states at omega for A_tau up to ``A_max`` [N m] (or the torque peak).

    Two pieces at most. The first from rest: A_tau -> 0 on the linear
    response of k_ns(0), upward. The second on the resonant branch, where
    one coexists with the first at A_max without joining it below A_max:
    seeded at A_max by the DF balance's large-amplitude point at omega
    (``law``: pipeline.model.describing_function.df_law of the exact law;
    none for a law without one), solved by the harmonic balance and
    followed down in A_tau, through its fold, until it turns back above
    A_max, meets the first piece, or ends.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE, or any law with ``torque`` and ``stiffness``
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    A_max : float
        Largest input amplitude [N m] the arc runs to.
    theta_limit : float
        The arc stops where the orbit's peak deflection [rad] reaches it (the torque peak).
    law : DFLaw or None
        The DF balance that seeds the resonant piece.

    Returns
    -------
    AmplitudeArc
    """
    k0 = float(nsee.stiffness(np.zeros(1))[0])
    H_lin = 1.0 / (k0 - J * omega**2 + 1j * D * omega)  # theta = Im(H A e^{i w t}) for the linear spring
    system = _System(nsee, J, D, omega, A_max, max(min(A_max * abs(H_lin), theta_limit), 1e-12), MIN_HARMONICS)
    A0 = START_SHARE * A_max
    x0 = np.zeros(2 * MIN_HARMONICS)
    x0[0], x0[1] = A0 * H_lin.imag, A0 * H_lin.real
    try:
        x0 = solve_fixed_frequency(system.problem(A0), x0, omega)
    except (RuntimeError, np.linalg.LinAlgError):
        empty = np.zeros(0)
        return AmplitudeArc(
            omega,
            empty,
            np.zeros((0, 2 * MIN_HARMONICS)),
            MIN_HARMONICS,
            empty.astype(bool),
            empty,
            ("not_started",),
            empty.astype(int),
        )
    pieces = [_trace(system, _scaled(system, x0, A0), +1.0, theta_limit, None)]
    seed = _resonant_seed(system, law, pieces[0][0])
    if seed is not None:
        pieces.append(_trace(system, seed, -1.0, theta_limit, pieces[0][0]))
    n = 2 * system.harmonics
    # the resonant piece reversed, so that A_tau rises along its stable part as along the first's
    ordered = [(ys, ts) if k == 0 else (ys[::-1], [-t for t in ts[::-1]]) for k, (ys, ts, _) in enumerate(pieces)]
    Y = np.vstack([[_grown(y, n) for y in ys] for ys, _ in ordered])
    T = np.vstack([[_grown(t, n) for t in ts] for _, ts in ordered])
    piece = np.concatenate([np.full(len(ys), k) for k, (ys, _, _) in enumerate(pieces)])
    ends = np.concatenate([[True], piece[1:] != piece[:-1]]) | np.concatenate([piece[1:] != piece[:-1], [True]])
    Y = _recorrected(system, Y, T, ends)
    rising = T[:, -1] > 0
    A_tau = Y[:, -1] * A_max
    X = Y[:, :-1] * system.x_ref
    turns = np.flatnonzero((rising[1:] != rising[:-1]) & (piece[1:] == piece[:-1]))
    return AmplitudeArc(
        omega=omega,
        A_tau=A_tau,
        X=X,
        harmonics=system.harmonics,
        stable=_stable(system.problem(A_max), X, omega, rising, piece),
        folds=0.5 * (A_tau[turns] + A_tau[turns + 1]),
        ends=tuple(end for _, _, end in pieces),
        piece=piece,
    )


def _stable(p, X, omega, rising, piece):
    """Whether each orbit's Floquet multipliers lie inside the unit circle.

    Computed at every STABILITY_STRIDE-th orbit, at each end of a piece and
    next to each fold (where a saddle-node's stability changes), then at
    every orbit between two computed ones that differ, until no two
    neighbouring computed ones do: stability changes rarely along an arc,
    and each multiplier costs a period of Hill's equation.
    """
    n = X.shape[0]
    known = np.zeros(n, bool)
    stable = np.zeros(n, bool)
    edges = np.flatnonzero((rising[1:] != rising[:-1]) | (piece[1:] != piece[:-1]))
    todo = np.unique(np.concatenate([np.arange(0, n, STABILITY_STRIDE), [n - 1], edges, edges + 1]))
    while todo.size:
        mu = floquet_multipliers(p, X[todo], np.full(todo.size, omega))
        stable[todo], known[todo] = np.max(np.abs(mu), axis=1) < 1.0, True
        rows = np.flatnonzero(known)
        differ = rows[:-1][stable[rows[:-1]] != stable[rows[1:]]]
        after = rows[1:][stable[rows[:-1]] != stable[rows[1:]]]
        todo = np.unique(np.concatenate([np.arange(a + 1, b) for a, b in zip(differ, after)] or [np.zeros(0, int)]))
        todo = todo[~known[todo]]
    for a, b in zip(np.flatnonzero(known)[:-1], np.flatnonzero(known)[1:]):
        stable[a + 1 : b] = stable[a]  # between two that agree
    return stable


def _recorrected(system, Y, T, ends):
    """Y with each orbit found at a smaller H corrected again at the arc's final H.

    Zero-padding an orbit leaves its omitted harmonics out of the balance;
    Newton puts them in: at the orbit's own input amplitude, always at a
    piece's ends (``ends``: they must keep the input cap), or along its
    tangent near a fold, where a fixed amplitude has no neighbouring orbit. An orbit that cannot be
    corrected stays as it was, and its residual says so (the stage records it).
    """
    Y = Y.copy()
    for i, (y, t) in enumerate(zip(Y, T)):
        x, A = system.orbit(y)
        if np.max(np.abs(residual(system.problem(A), x, system.omega)[0])) <= RESIDUAL_TOL * A / 10:
            continue
        corrected = None
        if abs(t[-1]) > FOLD_SLOPE or ends[i]:
            try:
                corrected = _scaled(system, solve_fixed_frequency(system.problem(A), x, system.omega), A)
            except (RuntimeError, np.linalg.LinAlgError):
                corrected = None
        if corrected is None:
            corrected, _ = arclength.correct(system, y, t, NEWTON_TOL, NEWTON_MAX_ITER)
        if corrected is not None:
            Y[i] = corrected
    return Y


def _scaled(system, x, A):
    return np.concatenate([x / system.x_ref, [A / system.A_ref]])


def _resonant_seed(system, law, first):
    """Scaled y of the resonant orbit at A_max, if one is there apart from the first piece; else None."""
    if law is None:
        return None
    omega, A_max = system.omega, system.A_ref
    try:
        amplitude, phi = first_harmonic.point_at_frequency(law, *system.args[1:], A_max, omega, branch="low")
    except ValueError:
        return None
    x = np.zeros(2 * system.harmonics)
    # the DF balance's theta = A sin(omega t - phi): a_1 = -A sin(phi), b_1 = A cos(phi)
    x[0], x[1] = -amplitude * np.sin(phi), amplitude * np.cos(phi)
    try:
        x = solve_fixed_frequency(system.problem(A_max), x, omega)
    except (RuntimeError, np.linalg.LinAlgError):
        return None
    y = _scaled(system, x, A_max)
    if min(np.linalg.norm(_grown(p, y.size - 1) - y) for p in first) < JOIN_DISTANCE:
        return None  # the first piece's own orbit: nothing coexists there
    return y


def _trace(system, y, direction, theta_limit, other):
    """Follow the arc from y, A_tau first moving in ``direction``: (points, tangents, end).

    Stops at A_max, below the start share, at the torque peak, where it
    comes within JOIN_DISTANCE of a point of ``other`` (the first piece),
    or after MAX_POINTS.
    """
    A_max = system.A_ref
    t = arclength.tangent(system, y, np.concatenate([np.zeros(y.size - 1), [direction]]))
    points, tangents = [y], [t]
    step, end = STEP_INITIAL, "max_points"
    while len(points) < MAX_POINTS:
        y_new, its = arclength.correct(system, y + step * t, t, NEWTON_TOL, NEWTON_MAX_ITER)
        if y_new is None:
            step /= 2
            if step < STEP_MIN:
                end = "stalled"
                break
            continue
        x, A = system.orbit(y_new)
        if omitted_harmonic(system.problem(A), x) > HB_RTOL and system.harmonics < MAX_HARMONICS:
            system.harmonics = min(MAX_HARMONICS, system.harmonics + max(2, system.harmonics // 2))
            n = 2 * system.harmonics
            y, t = _grown(y, n), _grown(t, n)
            points, tangents = [_grown(p, n) for p in points], [_grown(p, n) for p in tangents]
            continue
        t_new = arclength.tangent(system, y_new, t)
        if np.arccos(np.clip(t_new @ t, -1.0, 1.0)) > MAX_TURN and step > STEP_MIN:
            step /= 2
            continue
        if A >= A_max:
            y_new, t_new = _at_amplitude(system, y, y_new, t_new, A_max)
            points.append(y_new), tangents.append(t_new)
            end = "amplitude_end"
            break
        if A <= START_SHARE * A_max:
            end = "amplitude_start"
            break
        # the harmonics' amplitudes summed bound the peak from above: sampled only where they reach the limit
        if np.hypot(x[0::2], x[1::2]).sum() >= theta_limit and _peak_deflection(system, y_new) >= theta_limit:
            y_end = _at_deflection(system, y, y_new, theta_limit)
            if y_end is not None:
                points.append(y_end), tangents.append(arclength.tangent(system, y_end, t_new))
            end = "torque_peak"
            break
        if other is not None and min(np.linalg.norm(_grown(p, y_new.size - 1) - y_new) for p in other) < JOIN_DISTANCE:
            end = "joined"
            break
        points.append(y_new), tangents.append(t_new)
        y, t = y_new, t_new
        step = min(STEP_MAX, step * 1.5) if its <= 3 else step
    return points, tangents, end


def _grown(v, n):
    """A scaled (x, A) vector with its coefficients zero-padded to n."""
    return np.concatenate([_padded(v[:-1], n // 2), v[-1:]])


def _at_amplitude(system, y_prev, y_next, t_next, A):
    """The orbit at exactly A between two arc points (a fixed-amplitude Newton), and its tangent."""
    s = (A / system.A_ref - y_prev[-1]) / (y_next[-1] - y_prev[-1])
    x0 = system.orbit(y_prev + s * (y_next - y_prev))[0]
    try:
        x = solve_fixed_frequency(system.problem(A), x0, system.omega)
    except (RuntimeError, np.linalg.LinAlgError):
        return y_next, t_next
    y = np.concatenate([x / system.x_ref, [A / system.A_ref]])
    return y, arclength.tangent(system, y, t_next)


def _peak_deflection(system, y):
    x, A = system.orbit(y)
    return float(periodic_peak(time_samples(system.problem(A), x, MEASURE_SAMPLES * 2 * system.harmonics))[0])


def _at_deflection(system, y_prev, y_next, theta_limit):
    """The orbit whose peak deflection is theta_limit, between two arc points (Brent on A_tau)."""

    def excess(A):
        x0 = system.orbit(y_prev)[0]
        return (
            _peak_deflection(
                system,
                np.concatenate(
                    [solve_fixed_frequency(system.problem(A), x0, system.omega) / system.x_ref, [A / system.A_ref]]
                ),
            )
            - theta_limit
        )

    lo, hi = y_prev[-1] * system.A_ref, y_next[-1] * system.A_ref
    try:
        if lo >= hi or excess(lo) >= 0:
            return None
        A = brentq(excess, lo, hi, xtol=1e-12 * hi)
        x = solve_fixed_frequency(system.problem(A), system.orbit(y_prev)[0], system.omega)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        return None
    return np.concatenate([x / system.x_ref, [A / system.A_ref]])


def orbit_samples(nsee, J, D, arc):
    """tau_act, theta' and tau_ns over one period of each orbit of ``arc``, (n, samples) each.

    Returns
    -------
    (ndarray, ndarray, ndarray)
        The drive's torque A_tau sin(omega t) [N m], its speed theta'(t)
        [rad/s] and the output torque tau_ns(theta(t)) [N m].
    """
    p = problem(nsee, J, D, 1.0, arc.harmonics, arc.omega)
    samples = MEASURE_SAMPLES * 2 * arc.harmonics
    k = np.repeat(p.orders, 2) * arc.omega
    dX = np.empty_like(arc.X)  # d/dt (a cos + b sin) = k omega (b cos - a sin)
    dX[:, 0::2], dX[:, 1::2] = k[0::2] * arc.X[:, 1::2], -k[1::2] * arc.X[:, 0::2]
    theta = time_samples(p, arc.X, samples)
    phase = 2 * np.pi * np.arange(samples) / samples
    return arc.A_tau[:, None] * np.sin(phase), time_samples(p, dX, samples), law_samples(nsee, theta)


@dataclass(frozen=True)
class Deliverable:
    """The two figures of one frequency (``deliverable``), each with what bounds it.

    Attributes
    ----------
    guaranteed_Nm, best_case_Nm : float
        Peak output torque [N m]: at the input amplitude where every stable
        steady state is within the limits, the least of them; and of any
        stable steady state within them. NaN where no orbit of the arc is.
    guaranteed_input_Nm, best_case_input_Nm : float
        The input amplitude A_tau [N m] of each.
    guaranteed_limit, best_case_limit : str
        What keeps each from going higher (BOUNDS): a name of
        pipeline.model.motor.LIMITS, or another key of BOUNDS, or how the
        orbit's piece ended (END_STATUSES) where it is the piece's last.
    guaranteed_index, best_case_index : int
        The orbit (row of the refined arc) each is read at; -1 for none.
    arc : AmplitudeArc
        The arc with the orbits where a limit binds added.
    """

    guaranteed_Nm: float
    guaranteed_input_Nm: float
    guaranteed_limit: str
    guaranteed_index: int
    best_case_Nm: float
    best_case_input_Nm: float
    best_case_limit: str
    best_case_index: int
    arc: AmplitudeArc


def deliverable(nsee, J, D, arc, motor):
    """The guaranteed and best-case output of ``arc`` within ``motor``'s limits (None: unlimited).

    Each figure is read at an orbit solved where it is bounded, not at the
    nearest sampled one: the arc gets the orbits at its folds and where
    stability changes (``_with_edges``), where a stable segment's usage of
    a limit crosses 1 (``_with_crossings``), and on every stable segment at
    the input amplitudes where another one starts or ends
    (``_with_boundaries``), each by Brent's method or a fixed-amplitude
    Newton; a figure at an interior peak of the output is then maximised
    along its segment (``_with_peaks``).

    Returns
    -------
    Deliverable
    """
    if arc.A_tau.size == 0:
        return Deliverable(np.nan, np.nan, arc.end, -1, np.nan, np.nan, arc.end, -1, arc)
    arc = _with_folds(nsee, J, D, arc)
    if motor is not None:
        arc = _with_crossings(nsee, J, D, arc, motor)
    d = _reduced(nsee, J, D, _with_boundaries(nsee, J, D, arc), motor)
    # the stability changes that bound a figure are those near it: refined there (each costs Floquet
    # multipliers), with the limit crossings next to them, until the figures stay where they are
    for _ in range(EDGE_PASSES):
        refined = _with_edges(nsee, J, D, arc, _windows(d))
        if refined is arc:
            break
        arc = refined if motor is None else _with_crossings(nsee, J, D, refined, motor)
        d = _reduced(nsee, J, D, _with_boundaries(nsee, J, D, arc), motor)
    peaked = _with_peaks(nsee, J, D, d.arc, d)
    return _reduced(nsee, J, D, peaked, motor) if peaked is not d.arc else d


def _windows(d):
    """The input-amplitude spans [N m] around each figure in which an edge may bound it.

    Three of the arc's sampled amplitudes on either side, over every piece:
    a coexisting state's edge is on another piece than the figure's.
    """
    levels, out = np.unique(d.arc.A_tau), []
    for i in (d.guaranteed_index, d.best_case_index):
        if i >= 0:
            k = int(np.searchsorted(levels, d.arc.A_tau[i]))
            out.append((float(levels[max(k - 3, 0)]), float(levels[min(k + 3, levels.size - 1)])))
    return out


def _with_folds(nsee, J, D, arc):
    """``arc`` with the orbit at each of its folds solved for, and ``folds`` at their solved amplitudes.

    A fold orbit (a multiplier at 1) counts as stable where the orbit on
    either side of it is: it is that stable run's end.
    """
    A = arc.A_tau
    rising = np.sign(np.diff(A))
    same = arc.piece[1:] == arc.piece[:-1]
    turns = np.flatnonzero((rising[1:] != rising[:-1]) & same[1:] & same[:-1])  # A turns at row k + 1
    if not turns.size:
        return arc
    system = _solver(nsee, J, D, arc)
    rows, folds = [], []
    for k in turns:
        found = _fold(system, arc, k + 1) or _fold(system, arc, k)
        if found is not None and all(found[0] != r[0] for r in rows):
            j = found[0]
            rows.append((*found, bool(arc.stable[j] or arc.stable[j + 1])))
            folds.append(found[1])
    return replace(_inserted(arc, rows, edges=True), folds=np.array(folds) if folds else arc.folds)


def _reduced(nsee, J, D, arc, motor):
    """The two figures of ``arc`` as it is (Deliverable)."""
    tau_act, speed, tau_out = orbit_samples(nsee, J, D, arc)
    out = periodic_peak(tau_out)
    use = motor.usage(tau_act, speed) if motor is not None else np.zeros((out.size, len(LIMITS)))
    within = np.all(use <= 1.0 + 1e-9, axis=1)
    segments = _segments(arc.stable, arc.A_tau, arc.piece)
    g = _guaranteed(arc.A_tau, out, use, within, segments)
    on_segment = np.zeros(out.size, bool)
    for a, b in segments:
        on_segment[a : b + 1] = True
    best = np.flatnonzero(within & on_segment)
    b = int(best[np.argmax(out[best])]) if best.size else -1
    return Deliverable(
        *_figures(arc, out, use, within, segments, g, guaranteed=True),
        *_figures(arc, out, use, within, segments, b, guaranteed=False),
        arc,
    )


def _solver(nsee, J, D, arc):
    """The arc's scaled balance (_System) again, for corrections after the trace."""
    x_ref = max(float(np.max(np.abs(arc.X))), 1e-12)
    return _System(nsee, J, D, arc.omega, float(np.max(arc.A_tau)), x_ref, arc.harmonics)


def _state_at(nsee, J, D, arc, i, A):
    """The orbit at input A [N m] between rows i and i + 1 (fixed-amplitude Newton from their line); None if it fails."""
    s = (A - arc.A_tau[i]) / (arc.A_tau[i + 1] - arc.A_tau[i])
    guess = (1 - s) * arc.X[i] + s * arc.X[i + 1]
    try:
        return solve_fixed_frequency(problem(nsee, J, D, A, arc.harmonics, arc.omega), guess, arc.omega)
    except (RuntimeError, np.linalg.LinAlgError):
        return None


def _inserted(arc, rows, edges=False):
    """``arc`` with orbits added: ``rows`` of (after row i, A_tau, x[, stable]), stable unless said, in any order.

    With ``edges`` the added rows are edges (``refined`` records them); the
    rows after each shift by what is added before them.
    """
    if not rows:
        return arc
    rows = sorted(
        rows, key=lambda r: (r[0], r[1] * np.sign(arc.A_tau[min(r[0] + 1, arc.A_tau.size - 1)] - arc.A_tau[r[0]]))
    )
    A, X, stable, piece = list(arc.A_tau), list(arc.X), list(arc.stable), list(arc.piece)
    at = [i + 1 + added for added, (i, *_) in enumerate(rows)]
    for j, (i, a, x, *flag) in zip(at, rows):
        A.insert(j, a), X.insert(j, x), stable.insert(j, flag[0] if flag else True), piece.insert(j, arc.piece[i])
    # an earlier row r moves down by the rows added after rows before it (at_k - k - 1 < r)
    moved = {int(r + np.searchsorted(np.array(at) - np.arange(len(at)), r, side="right")) for r in arc.refined}
    # an edge's row and the one before it: the stability flips next to one of them
    refined = moved | ({j - 1 for j in at} | set(at) if edges else set())
    return replace(
        arc,
        A_tau=np.array(A),
        X=np.array(X),
        stable=np.array(stable),
        piece=np.array(piece),
        refined=frozenset(refined),
    )


def _critical(nsee, J, D, arc, x, A):
    """The largest Floquet multiplier's modulus of orbit x at input A, less 1."""
    p = problem(nsee, J, D, A, arc.harmonics, arc.omega)
    return float(np.max(np.abs(floquet_multipliers(p, x[None, :], np.array([arc.omega]))))) - 1.0


def _with_edges(nsee, J, D, arc, windows):
    """``arc`` with the orbits at its folds and where its stability changes, within ``windows``; ``arc`` if none.

    Only a change between two rows whose input amplitudes meet a window
    [lo, hi] [N m] is refined (the others bound no figure), and one that an
    earlier pass refined already is left: its refined row is stable, and so
    the flip lies past it.

    A fold (the input amplitude turns back) by Brent on the arclength step
    from the last row before it, on the tangent's A_tau component; a change
    of stability without one by Brent on A_tau, on the critical Floquet
    multiplier's modulus. Each added orbit is the stable side's end.
    """
    system = _solver(nsee, J, D, arc)
    rows = []
    for i in range(arc.A_tau.size - 1):
        if arc.piece[i] != arc.piece[i + 1] or arc.stable[i] == arc.stable[i + 1]:
            continue
        lo, hi = sorted((arc.A_tau[i], arc.A_tau[i + 1]))
        if not any(lo <= b and a <= hi for a, b in windows) or i in arc.refined:
            continue
        turns = i + 2 < arc.A_tau.size and np.sign(arc.A_tau[i + 1] - arc.A_tau[i]) != np.sign(
            arc.A_tau[i + 2] - arc.A_tau[i + 1]
        )
        turns |= i > 0 and np.sign(arc.A_tau[i + 1] - arc.A_tau[i]) != np.sign(arc.A_tau[i] - arc.A_tau[i - 1])
        found = _fold(system, arc, i) if turns else None
        if found is None and arc.A_tau[i + 1] != arc.A_tau[i]:
            change = _stability_change(nsee, J, D, arc, i)
            found = None if change is None else (i, *change)
        if found is not None and all(found[0] != r[0] for r in rows):
            rows.append(found)
    return _inserted(arc, rows, edges=True) if rows else arc


def _fold(system, arc, i):
    """(k, A_tau, x) of the fold between rows k, k + 1, next to rows i, i + 1; None if none is bracketed.

    At the fold the tangent's A_tau component vanishes.

    The fold lies between two neighbouring rows; with the stability flip
    sampled at rows i, i + 1 it is between i - 1 and i + 2.
    """
    for k in (i, i - 1, i + 1):
        if 0 <= k < arc.A_tau.size - 1 and arc.piece[k] == arc.piece[k + 1]:
            found = _fold_between(system, arc, k)
            if found is not None:
                return (k, *found)
    return None


def _fold_between(system, arc, k):
    """The fold between rows k and k + 1 by Brent on the arclength step along their chord, or None."""
    y0 = np.concatenate([arc.X[k] / system.x_ref, [arc.A_tau[k] / system.A_ref]])
    y1 = np.concatenate([arc.X[k + 1] / system.x_ref, [arc.A_tau[k + 1] / system.A_ref]])
    length = float(np.linalg.norm(y1 - y0))
    t0 = (y1 - y0) / length

    def point(s):
        y, _ = arclength.correct(system, y0 + s * t0, t0, NEWTON_TOL, NEWTON_MAX_ITER)
        if y is None:
            raise RuntimeError("the corrector failed near the fold")
        return y

    def slope(s):
        return float(arclength.tangent(system, point(s), t0)[-1])

    try:
        s = brentq(slope, 0.0, length, xtol=1e-14)
        y = point(s)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        return None
    x, A = system.orbit(y)
    return A, x


def _stability_change(nsee, J, D, arc, i):
    """(A_tau, x) where the critical multiplier crosses the unit circle between rows i and i + 1; None if Brent fails."""

    def crit(A):
        x = _state_at(nsee, J, D, arc, i, A)
        if x is None:
            raise RuntimeError("no orbit")
        return _critical(nsee, J, D, arc, x, A)

    lo, hi = sorted((arc.A_tau[i], arc.A_tau[i + 1]))
    try:
        A = brentq(crit, lo, hi, xtol=1e-11 * hi, rtol=1e-11)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        return None
    x = _state_at(nsee, J, D, arc, i, A)
    return None if x is None else (A, x)


def _with_boundaries(nsee, J, D, arc):
    """``arc`` with each stable segment's orbits at the input amplitudes where another segment starts or ends.

    There the set of coexisting states changes, so the guaranteed figure is
    bounded there; each state is solved at it rather than interpolated.
    """
    segments = _segments(arc.stable, arc.A_tau, arc.piece)
    ends = sorted({float(arc.A_tau[k]) for a, b in segments for k in (a, b)})
    rows = []
    for a, b in segments:
        A = arc.A_tau[a : b + 1]
        for e in ends:
            if not A[0] < e < A[-1] or np.min(np.abs(A - e)) <= 1e-12 * e:
                continue
            i = a + int(np.searchsorted(A, e)) - 1
            x = _state_at(nsee, J, D, arc, i, e)
            if x is not None:
                rows.append((i, e, x))
    return _inserted(arc, rows)


def _with_peaks(nsee, J, D, arc, d):
    """``d.arc`` with the orbits at each figure's interior peak, or ``d.arc`` itself.

    The best case's peak is its own state's output; the guaranteed figure's
    is that of the least output over the stable states at the input, which
    may peak where two of them cross. Either is maximised by bounded Brent
    on A_tau between the figure's neighbouring rows, every state there
    solved at each trial.
    """
    segments = _segments(arc.stable, arc.A_tau, arc.piece)
    rows = []
    for i, limit, guaranteed in (
        (d.guaranteed_index, d.guaranteed_limit, True),
        (d.best_case_index, d.best_case_limit, False),
    ):
        own = next((seg for seg in segments if seg[0] <= i <= seg[1]), None)
        if limit != "interior" or own is None or not own[0] < i < own[1]:
            continue
        lo, hi = arc.A_tau[i - 1], arc.A_tau[i + 1]
        chosen = segments if guaranteed else [own]

        def states(A):
            found = []
            for a, b in chosen:
                if not arc.A_tau[a] <= A <= arc.A_tau[b]:
                    continue
                j = min(a + int(np.searchsorted(arc.A_tau[a : b + 1], A)) - 1, b - 1)
                x = _state_at(nsee, J, D, arc, max(j, a), A)
                if x is None:
                    return None
                found.append((max(j, a), x))
            return found

        def negative(A):
            found = states(A)
            if not found:
                return np.inf
            one = replace(arc, A_tau=np.full(len(found), A), X=np.array([x for _, x in found]))
            return -float(np.min(periodic_peak(orbit_samples(nsee, J, D, one)[2])))

        best = minimize_scalar(negative, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * hi})
        found = states(best.x)
        if found and -best.fun > -negative(arc.A_tau[i]):
            rows += [(j, float(best.x), x) for j, x in found]
    return _inserted(d.arc, rows) if rows else d.arc


def _figures(arc, out, use, within, segments, i, guaranteed):
    """(output, input, limit, row) of orbit i, with what keeps it from going higher (Deliverable's *_limit)."""
    if i < 0:  # no stable orbit within the limits: the smallest input's first broken limit, or none stable
        first = use[0]
        return np.nan, np.nan, (LIMITS[int(np.argmax(first))] if np.max(first) > 1.0 else "no_stable_state"), -1
    A, piece = arc.A_tau, arc.piece
    top = np.max(A)
    a, b = next(seg for seg in segments if seg[0] <= i <= seg[1])
    if np.max(use[i]) >= 1.0 - 1e-6:
        limit = LIMITS[int(np.argmax(use[i]))]
    elif i < b:  # its own state goes on within the limits (a crossing would have been added)
        others = [seg for seg in segments if seg != (a, b) and A[seg[0]] <= A[i + 1] <= A[seg[1]]]
        broken = [
            np.max([np.interp(A[i + 1], A[c : d + 1], use[c : d + 1, j]) for j in range(use.shape[1])]) > 1.0
            for c, d in others
        ]
        limit = "coexisting" if guaranteed and any(broken) else "interior"
    elif A[i] >= top * (1 - 1e-9):  # at the input cap (the resonant piece starts there: its end is the other)
        limit = "amplitude_end"
    elif A[i] >= np.max(A[piece == piece[i]]) * (1 - 1e-9):
        limit = arc.ends[piece[i]]
    else:
        # the unstable stretch after it: a saddle-node's turns back in A_tau, a symmetry breaking's does not
        after = np.flatnonzero((piece == piece[i]) & (np.arange(A.size) > i))
        stretch = after[: np.argmax(arc.stable[after]) if arc.stable[after].any() else after.size]
        steps = np.diff(A[np.concatenate([[i], stretch])])
        limit = "unstable" if stretch.size and (steps > 0).all() else "fold"
    return float(out[i]), float(A[i]), limit, int(i)


def _segments(stable, A, piece):
    """(first, last) row of each run of stable orbits of one piece along which A_tau rises.

    A run starts at a stable row after an unstable one, a row of another
    piece, or one at no smaller A_tau (a fold between two rows).
    """
    out = []
    for k in np.flatnonzero(stable):
        if out and out[-1][1] == k - 1 and piece[k] == piece[k - 1] and A[k] > A[k - 1]:
            out[-1] = (out[-1][0], int(k))
        else:
            out.append((int(k), int(k)))
    return out


def _guaranteed(A, out, use, within, segments):
    """Row of the guaranteed figure: over the input amplitudes, the least stable output where all are within.

    At each stable orbit's A_tau the other stable segments covering it are
    read by linear interpolation along their own orbits.
    """
    best, best_out = -1, -np.inf
    eps = 1e-9 * np.max(A)
    for i in np.argsort(A, kind="stable"):
        # two pieces that both end at the largest input meet there to rounding; another state that
        # starts at this very input (at its fold) is not counted: the figure is the supremum as the
        # input comes up to where that state appears
        states = [
            (a, b)
            for a, b in segments
            if (A[a] - eps <= A[i] if a <= i <= b else A[a] + eps < A[i]) and A[i] <= A[b] + eps
        ]
        if not any(a <= i <= b for a, b in states):
            continue  # an unstable orbit: no candidate
        outs, ok = [], True
        for a, b in states:
            rows = np.arange(a, b + 1)
            o = np.interp(A[i], A[rows], out[rows])
            u = np.array([np.interp(A[i], A[rows], use[rows, j]) for j in range(use.shape[1])])
            inside = bool(within[i]) if a <= i <= b else bool(np.all(u <= 1.0 + 1e-9))
            ok &= inside
            outs.append(o)
        if ok and min(outs) > best_out:
            best, best_out = int(i), min(outs)
    return best


def _with_crossings(nsee, J, D, arc, motor):
    """``arc`` with an orbit added wherever a stable segment's largest usage crosses 1."""
    tau_act, speed, _ = orbit_samples(nsee, J, D, arc)
    worst = np.max(motor.usage(tau_act, speed), axis=1) - 1.0
    rows = []
    for i in range(arc.A_tau.size - 1):
        same = arc.stable[i] and arc.stable[i + 1] and arc.piece[i] == arc.piece[i + 1]
        if not same or arc.A_tau[i + 1] <= arc.A_tau[i] or np.sign(worst[i]) == np.sign(worst[i + 1]):
            continue
        if min(abs(worst[i]), abs(worst[i + 1])) < 1e-9:  # a crossing solved for already
            continue
        point = _crossing(nsee, J, D, arc, motor, i)
        if point is not None:
            rows.append((i, *point))
    return _inserted(arc, rows)


def _crossing(nsee, J, D, arc, motor, i):
    """(A_tau, x) of the orbit between rows i and i + 1 whose largest usage is 1; None if Newton fails."""
    p = problem(nsee, J, D, 1.0, arc.harmonics, arc.omega)

    def solve(A):
        s = (A - arc.A_tau[i]) / (arc.A_tau[i + 1] - arc.A_tau[i])
        return solve_fixed_frequency(replace(p, A_tau=A), (1 - s) * arc.X[i] + s * arc.X[i + 1], arc.omega)

    def excess(A):
        one = replace(arc, A_tau=np.array([A]), X=solve(A)[None, :])
        tau_act, speed, _ = orbit_samples(nsee, J, D, one)
        return float(np.max(motor.usage(tau_act, speed))) - 1.0

    try:
        A = brentq(excess, arc.A_tau[i], arc.A_tau[i + 1], xtol=1e-13 * arc.A_tau[i + 1], rtol=1e-12)
        return A, solve(A)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        return None


def linear_deliverable(k, J, D, omega, motor, A_max):
    """(output [N m], input [N m], limit) of the linear spring k at omega within ``motor``: closed form.

    Without a motor (None) the input is ``A_max`` [N m], the arcs' largest.

    theta = Im(A_tau H e^{i omega t}), H = 1 / (k - J omega^2 + i D omega):
    the output k |H| A_tau, the speed omega |H| A_tau, and on a torque-speed
    line tau_act / stall + theta' / no_load = Im(A_tau (1 / stall + i omega
    H / no_load) e^{i omega t}). Each limit bounds A_tau linearly; the
    least bound binds.
    """
    H = 1.0 / (k - J * omega**2 + 1j * D * omega)
    if motor is None:
        return k * abs(H) * A_max, float(A_max), "amplitude_end"
    if motor.max_speed is not None:
        speed_bound = motor.max_speed / (omega * abs(H))
    else:
        speed_bound = 1.0 / abs(1.0 / motor.stall_torque + 1j * omega * H / motor.no_load_speed)
    bounds = np.array([motor.peak_torque, np.sqrt(2) * motor.continuous_torque, speed_bound])
    j = int(np.argmin(bounds))
    return k * abs(H) * bounds[j], float(bounds[j]), LIMITS[j]
