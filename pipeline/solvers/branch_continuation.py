"""Pseudo-arclength continuation of the multi-harmonic balance in frequency.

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

Its parameters (problem, x, X, omega) are pipeline.solvers.harmonic_balance's.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from pipeline.model import describing_function, elastic_element
from pipeline.model.describing_function import amplitude_from_torque
from pipeline.solvers import arclength, balance_kernel, first_harmonic
from pipeline.solvers.harmonic_balance import (
    FFT_HARMONICS,
    HB_RTOL,
    MAX_HARMONICS,
    MIN_HARMONICS,
    NEWTON_MAX_ITER,
    NEWTON_TOL,
    Problem,
    aft_tables,
    omitted_harmonic,
    residual,
    solve_fixed_frequency,
    torque_harmonics,
)
from pipeline.solvers.orbit_measures import deflection_amplitude

# H falls by one only where the harmonic it would leave omitted is below this
# times HB_RTOL / 100 (_Continuation.adapt): the orbit at H - 1 has that omitted
# harmonic close to, not exactly at, its value at H, and the margin covers the gap.
DROP_MARGIN = 1.25
STEP_INITIAL, STEP_MIN, STEP_MAX = 1e-3, 1e-7, 2e-2  # arclength steps, scaled units
FOLD_STOP = 1e-15  # Brent tolerance on the arclength step to a fold


class Arc:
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
        law = elastic_element.compiled_law(p.nsee)
        if law is None or p.harmonics >= FFT_HARMONICS:
            return self.correct_numpy(y_pred, t)
        n = 2 * p.harmonics
        E, CS = aft_tables(p.harmonics, p.samples, p.symmetric)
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


def resize(v, harmonics):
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
            self.arcs[harmonics] = Arc(replace(self.base, harmonics=harmonics))
        return self.arcs[harmonics]

    def omitted(self, y, harmonics):
        return omitted_harmonic(self.arc(harmonics).p, y[:-1] * self.base.x_ref)

    def _omitted_and_top(self, y, harmonics):
        om, top = torque_harmonics(self.arc(harmonics).p, y[None, :-1] * self.base.x_ref)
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
        t_H = resize(t, harmonics)
        t_H /= np.linalg.norm(t_H)
        y_H, _ = arc.correct(resize(y, harmonics), t_H)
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
    law = describing_function.df_law(base.nsee, "exact")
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


def arc_deflection(arc, y):
    """max |theta(t)| [rad] of the scaled point y."""
    return float(deflection_amplitude(arc.p, y[None, :-1] * arc.p.x_ref)[0])


def beyond_limit(arc, y, theta_limit):
    """Whether max |theta(t)| of the scaled point y exceeds theta_limit [rad].

    The sum of the harmonics' amplitudes bounds the maximum: where it lies
    clearly below the limit (most points, far from the torque peak), the
    answer needs no samples of the orbit.
    """
    x = y[:-1] * arc.p.x_ref
    if np.sum(np.hypot(x[0::2], x[1::2])) * (1 + 1e-12) < theta_limit:
        return False
    return arc_deflection(arc, y) > theta_limit


def _refine_limit(arc, y, t, step, theta_limit):
    """The point between y and y + step t (tangent t) whose deflection is theta_limit."""

    def excess(s):
        y_s, _ = arc.correct(y + s * t, t)
        return np.inf if y_s is None else arc_deflection(arc, y_s) - theta_limit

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
        if beyond_limit(arc, y_new, theta_limit):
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
        if theta_limit is not None and beyond_limit(arc, y_new, theta_limit):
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
    return float(np.linalg.norm(resize(y, n // 2) - resize(z, n // 2)))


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
        if beyond_limit(cont.arc(start[2]), start[0], theta_limit):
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
    X = np.array([resize(p[0], H_max)[:-1] for p, _ in rows]).reshape(len(rows), 2 * H_max) * base.x_ref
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
