"""Branch switching at the pitchforks of the harmonic balance: symmetry breaking and period doubling.

Beyond the paper. Two bifurcations of a periodic orbit of
J theta'' + D theta' + tau_ns(theta) = A_tau sin(omega t) (eq. tns) give
birth to a family that a smaller balance cannot hold:

- **symmetry breaking** (a real Floquet multiplier through +1 away from a
  fold, on the half-wave symmetric orbit of pipeline.solvers.harmonic_balance): the
  new orbits carry the mean and the even harmonics. The symmetric orbit is
  embedded in the balance over every order 0, 1, ..., H - 1
  (multiharmonic.Problem with ``symmetric=False``; ``embed_symmetric``),
  where the new part is the even orders.
- **period doubling** (a multiplier through -1): the new orbits repeat
  after two input periods. The orbit is embedded in the balance at the base
  frequency Omega = omega / 2, its order k becoming 2k and the input moving
  to order 2 (``embed_doubled``), where the new part is the odd orders of
  Omega: a 1:2 subharmonic family.

Either way the embedded orbit solves the larger balance, and at the
bifurcation its Jacobian in x is singular with a null vector phi in the new
part (the old orbit's stiffness k_ns(theta(t)) couples no old order to a new
one, so the old block stays regular away from a fold). The old branch's
tangent lies in the old orders and omega, the new branch's in phi: the first
point is corrected on the hyperplane phi . (y - y_b) = SWITCH_STEP, which
the old branch never meets, so Newton can only land on the new branch.

A symmetry maps each new orbit to another with the new part's sign flipped
(theta(t) -> -theta(t + T/2) for symmetry breaking, a shift by one input
period for period doubling), with the same gain, deflection and
multipliers; one of the two is computed. The family is continued
(multiharmonic.follow) until its new part changes sign: it has returned to
the old orbits, and the crossing, extrapolated on the pitchfork's parabola
(omega - omega_c proportional to the new part squared), is matched to
another bifurcation point of the same kind ("rejoined"); or until one of
multiharmonic.FOLLOW_ENDS.

Shared parameters
-----------------
full : multiharmonic.Problem
    The larger balance (``symmetric=False``).
z : ndarray
    The old orbit's coefficients in it [rad].
omega : float
    The larger balance's base frequency at the bifurcation [rad/s].
parity : int
    The new part's orders: 0 (the even ones) or 1 (the odd ones).
"""

from dataclasses import replace

import numpy as np

from pipeline.model.budget import FAMILY_POINTS
from pipeline.solvers import branch_continuation, harmonic_balance

SWITCH_STEP = 1e-2  # scaled arclength from the bifurcation point to the first new orbit
NULL_RTOL = 1e-4  # the Jacobian's least singular value, relative to its next, at a switching point
MAX_POINTS = FAMILY_POINTS
REJOIN_RTOL = 1e-5  # |extrapolated crossing - partner| / partner frequency: the family ends on that bifurcation point
NEW_PARITY = {"symmetry_breaking": 0, "period_doubling": 1}


def embed_symmetric(problem, x):
    """A half-wave symmetric orbit in the balance over every order: (full problem, z), orders 0 .. 2H - 1.

    Returns
    -------
    (multiharmonic.Problem, ndarray)
        The problem with ``symmetric=False`` and 2H orders, and z (4H,)
        [rad]: the odd orders' coefficients from x, the others zero.
    """
    full = replace(problem, harmonics=2 * problem.harmonics, symmetric=False)
    z = np.zeros(4 * problem.harmonics)
    at = 2 * problem.orders
    z[at], z[at + 1] = x[0::2], x[1::2]
    return full, z


def embed_doubled(problem, x, omega):
    """An orbit of base frequency omega in the balance at omega / 2: (full problem, z, omega / 2).

    Its order k becomes order 2k, the input moves to order 2 forcing_order,
    and the orders run 0 .. 2 (highest order + 1) - 1.

    Returns
    -------
    (multiharmonic.Problem, ndarray, float)
    """
    H = 2 * (int(problem.orders[-1]) + 1)
    full = replace(
        problem, harmonics=H, symmetric=False, forcing_order=2 * problem.forcing_order, omega_ref=problem.omega_ref / 2
    )
    z = np.zeros(2 * H)
    at = 2 * (2 * problem.orders)
    z[at], z[at + 1] = x[0::2], x[1::2]
    return full, z, omega / 2


def part(problem, x, parity):
    """The coefficients of x at the orders of the given parity (0: even, the mean's included; 1: odd).

    Returns
    -------
    ndarray
    """
    pairs = np.asarray(x).reshape(-1, 2)
    return pairs[problem.orders % 2 == parity].ravel()


def switch(full, z, omega, parity):
    """The first new orbit off the bifurcation point (z, omega), or an error.

    Returns
    -------
    (multiharmonic._Continuation, (ndarray, ndarray, int), float)
        The larger balance's continuation, the first point (scaled y, unit
        tangent, H) and the ratio of the Jacobian's two least singular
        values at the point.

    Raises
    ------
    RuntimeError
        Where the Jacobian is regular at the point, or its null vector is
        not in the new part, or the corrector does not leave the old orbit.
    """
    _, R_x, _ = harmonic_balance.residual(full, z, omega)
    _, s, Vt = np.linalg.svd(R_x)
    # the null direction against the next: the largest grows with the orders' J k^2 omega^2
    ratio = float(s[-1] / s[-2])
    phi = Vt[-1]
    if ratio > NULL_RTOL or np.linalg.norm(part(full, phi, parity)) < 1 - NULL_RTOL:
        raise RuntimeError(
            f"no null vector in the new orders at {omega / (2 * np.pi):.6g} Hz (singular value ratio {ratio:.3g})"
        )
    # which of the mirror pair is followed: the one whose largest new coefficient
    # is positive (the SVD's sign is rounding's to choose)
    new = part(full, phi, parity)
    if new[np.argmax(np.abs(new))] < 0:
        phi = -phi
    cont = branch_continuation._Continuation(full)
    arc = cont.arc(full.harmonics)
    y_b = np.concatenate([z / full.x_ref, [omega / full.omega_ref]])
    t0 = np.concatenate([phi, [0.0]])
    step = SWITCH_STEP
    while step >= branch_continuation.STEP_MIN:
        y1, _ = arc.correct(y_b + step * t0, t0)
        if y1 is not None and np.linalg.norm(part(full, y1[:-1], parity)) > step / 2:
            return cont, (y1, arc.tangent(y1, t0), full.harmonics), ratio
        step /= 2
    raise RuntimeError(f"the corrector did not leave the old orbit at {omega / (2 * np.pi):.6g} Hz")


def _sign_event(full, parity):
    """event(y, y_ref) of multiharmonic.follow: the new parts' product, negative once the family crosses the old orbits."""

    def event(y, y_ref):
        n = min(y.size, y_ref.size) - 1
        p = replace(full, harmonics=n // 2)
        return float(part(p, y[:n], parity) @ part(p, y_ref[:n], parity))

    return event


def family(full, z, omega, parity, omega_range, theta_limit, partners=(), kind="symmetry_breaking"):
    """The family born at the bifurcation point (z, omega) of the larger balance.

    Parameters
    ----------
    omega_range : (float, float)
        The base frequency's range [rad/s].
    theta_limit : float
        The torque-peak deflection [rad]: the family ends there.
    partners : sequence of (ndarray, float)
        The other bifurcation points of the same kind on the same old
        orbits, as (z, omega) in the larger balance (any H).
    kind : str
        The ``point`` of the family's ends on the old orbits.

    Returns
    -------
    dict
        ``omega`` (base frequency) [rad/s], ``coefficients`` (n, 2 H_max)
        [rad] (orders 0 .. H_max - 1), ``harmonics`` and ``point`` (``kind``
        at the ends on the old orbits, "jump_down"/"jump_up" at a fold, ""
        otherwise) per point, in order from the bifurcation point (the
        first row); ``problem`` (the larger balance at H_max), ``end`` (a
        multiharmonic.FOLLOW_ENDS key, or "crossed": it returned to the old
        orbits away from every partner), ``null_ratio`` (the switching point's two least singular
        values' ratio), ``partner`` (the index in ``partners`` it ends on,
        or None) and ``rejoin_gap`` (the extrapolated crossing's distance
        from the nearest partner [rad/s]; NaN where it did not return).
    """
    cont, start, ratio = switch(full, z, omega, parity)
    points, end = branch_continuation.follow(
        cont, start, omega_range, MAX_POINTS, event=_sign_event(full, parity), theta_limit=theta_limit
    )
    rows = [(z, omega, full.harmonics, kind)]
    rows += [(p[0][:-1] * full.x_ref, p[0][-1] * full.omega_ref, p[2], p[3]) for p in points]
    out = dict(end=end, null_ratio=ratio, partner=None, rejoin_gap=np.nan)
    if end == "rejoined":
        w_c = _crossing(full, rows[-2], rows[-1], parity)
        gaps = [abs(w - w_c) for _, w in partners]
        k = int(np.argmin(gaps)) if gaps else None
        if k is None or gaps[k] > REJOIN_RTOL * partners[k][1]:
            out.update(end="crossed", rejoin_gap=min(gaps, default=np.nan))
        else:
            z_k, w_k = partners[k]
            rows.append((z_k, w_k, z_k.size // 2, kind))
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


EMBED = {
    "symmetry_breaking": lambda problem, x, omega: (*embed_symmetric(problem, x), omega),
    "period_doubling": embed_doubled,
}


def from_points(starts, kind, omega_range, theta_limit, limit=None):
    """The families born at the bifurcation points of one kind on one old family; a family that ends on another point accounts for it.

    With ``limit``, at most that many starts are tried (a start whose
    switching fails counts: it cost its work). Where there are more starts
    than that, they are tried from the highest frequency down (nearest the
    primary resonance), else in their own order; every start neither tried
    nor reached is yielded with None.

    Parameters
    ----------
    starts : list of (multiharmonic.Problem, ndarray, float)
        The old orbits at the points, as (problem, x, base omega), in order.
    kind : str
        "symmetry_breaking" or "period_doubling" (a NEW_PARITY key).
    omega_range : (float, float)
        The input frequency range [rad/s].
    theta_limit : float
        The torque-peak deflection [rad].
    limit : int, optional
        Most starts tried (pipeline.model.params.Continuation); None: every one.

    Yields
    ------
    (int, dict or str or None)
        The start's index and its family, or why switching failed, or None
        where the limit left it untried; the starts another family ended on
        are skipped.
    """
    embedded = [EMBED[kind](*s) for s in starts]
    reached, tried = set(), 0
    for i in try_order([s[2] for s in starts], limit):
        if i in reached:
            continue
        if limit is not None and tried >= limit:
            yield i, None
            continue
        tried += 1
        full, z, w = embedded[i]
        others = [j for j in range(len(starts)) if j != i]
        base_range = tuple(w_r / full.forcing_order for w_r in omega_range)
        try:
            fam = family(full, z, w, NEW_PARITY[kind], base_range, theta_limit, [embedded[j][1:] for j in others], kind)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as err:
            yield i, str(err)
            continue
        if fam["partner"] is not None:
            reached.add(others[fam["partner"]])
        yield i, fam


def try_order(omega, limit):
    """Indices of the starts in the order from_points tries them (its docstring).

    Parameters
    ----------
    omega : sequence of float
        Each start's frequency.
    limit : int or None
    """
    n = len(omega)
    if limit is None or n <= limit:
        return list(range(n))
    return sorted(range(n), key=lambda j: (-omega[j], j))


def _crossing(full, a, b, parity):
    """Base frequency [rad/s] where the family through rows a, b (x, omega, H, .) meets the old orbits.

    On the pitchfork's parabola omega = omega_c + c |e|^2, from the new parts e of the two rows.
    """
    ea = np.linalg.norm(part(replace(full, harmonics=a[2]), a[0][: 2 * a[2]], parity)) ** 2
    eb = np.linalg.norm(part(replace(full, harmonics=b[2]), b[0][: 2 * b[2]], parity)) ** 2
    return b[1] - (b[1] - a[1]) * eb / (eb - ea) if eb != ea else b[1]
