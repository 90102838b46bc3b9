"""Stage: the steady-state frequency response branches, three balances.

Beyond the paper. At every torque amplitude of the params file, over the
sweep range:

- ``df_maclaurin``, ``df_exact``: the first-harmonic balance with the
  closed-form DF of the Maclaurin law (eq. df) and with the numerical DF of
  the exact law (pipeline.solvers.first_harmonic), stability from the slow flow;
- ``multiharmonic``: the AFT harmonic balance of the exact physical model
  (pipeline.solvers.harmonic_balance), stability from Floquet multipliers.

Each branch is written in order along the curve (from its omega -> 0 end),
its folds inserted where they lie. ``gain_dB`` is the first-harmonic gain
N(A) A / A_tau for the DF balances and RMS(tau_hb)/RMS(tau_act) for the
multi-harmonic one (the steady-state gain of Sec. IV); ``deflection_rad``
is A, or max |theta(t)|. ``residual`` is the balance residual over A_tau
(the multi-harmonic one at the point's own H), ``omitted`` the largest
omitted harmonic over A_tau; ``stable`` is the stability criterion's
verdict, and true at a fold (the end of a stable branch: ``_stable``).
``critical_multiplier`` is the Floquet multiplier of largest modulus (real when it is outside the unit circle: +1 crossings
away from a fold break the half-wave symmetry, -1 crossings double the
period), ``mean_stiffness_Nm_per_rad`` the tangent stiffness averaged
along the orbit (the restoring stiffness of a mean offset; NaN for the
one-harmonic balances, like the last two). ``status`` says whether the point
meets its tolerances (POINT_STATUSES).

A branch need not cover the sweep range in one run: it can leave the
NSEE's static range (a deflection past the torque peak), leave the sweep
range and come back (a fold above the top frequency), or the continuation
can stop short. ``piece`` numbers the runs of a branch inside the sweep
range, and ``nfr_pieces.csv`` says for each run where it begins and ends
and why (PIECE_ENDS), with a row of status "not_found" for a branch that
no start reached.

The special orbits of each multi-harmonic branch go to ``nfr_orbits.json``,
for the stages that check or continue them: its bifurcation points (its
folds, and where the critical multiplier crosses the unit circle away from
a fold, located by floquet.critical_crossing: ``bifurcation_points``)
and the two orbits either side of its last 0 dB crossing
(``zero_db_points``).

Writes ``nfr_branches.csv``, ``nfr_pieces.csv`` and ``nfr_orbits.json``.
"""

import json
from dataclasses import replace

import numpy as np

from pipeline.build import stage
from pipeline.model import describing_function
from pipeline.solvers import branch_continuation, first_harmonic, floquet, harmonic_balance, orbit_measures

WRITES = {
    "nfr_branches.csv": "beyond the paper: the steady-state branches per amplitude and method (`df_maclaurin`, `df_exact`: first-harmonic balance; `multiharmonic`: harmonic balance of the exact model), in order along each curve from its low-frequency end: `piece` (the runs of the branch inside the sweep range, see `nfr_pieces.csv`), frequency, gain, deflection, `stable` (true at a fold: it ends a stable branch), `fold` (`jump_down`/`jump_up` where one lies), harmonics used, residual, omitted harmonic, critical Floquet multiplier, `mean_stiffness_Nm_per_rad` (the tangent stiffness averaged along the orbit: how it restores a mean offset), and `status` (`ok`; `truncated`: omitted harmonics above tolerance at the largest harmonic count; `residual`: the balance residual above 1e-9 A_tau)",
    "nfr_orbits.json": "beyond the paper: special orbits of the multi-harmonic branches, with their coefficients and harmonic count: `bifurcation_points` (folds, and where the critical Floquet multiplier crosses +1 or -1 away from a fold: symmetry breaking, period doubling; for the shooting check, bifurcations.csv) and `zero_db_points` (the two orbits either side of each branch's last 0 dB crossing; where fold_curves.py starts the 0 dB curve)",
    "nfr_pieces.csv": "per amplitude, method and piece of a branch: its points, where it begins and ends (`from_Hz`, `to_Hz`) and why (`from_end`, `to_end`: `range_end` of the sweep range, `torque_peak` where the deflection reaches the NSEE's torque-peak deflection, `stalled`, `turned_back` or `joined` for the continuation, `not_found` when no start converged), and `note` (a start that failed, in words)",
}
READS = ()

COLUMNS = (
    "method",
    "amplitude_Nm",
    "piece",
    "freq_Hz",
    "gain_dB",
    "deflection_rad",
    "stable",
    "fold",
    "harmonics",
    "residual",
    "omitted",
    "critical_multiplier",
    "mean_stiffness_Nm_per_rad",
    "status",
)
PIECE_COLUMNS = ("amplitude_Nm", "method", "piece", "points", "from_Hz", "from_end", "to_Hz", "to_end", "note")
# A point meets its tolerances ("ok"), or says which it misses.
RESIDUAL_TOL = harmonic_balance.RESIDUAL_TOL
# Why a piece of a branch begins or ends where it does.
PIECE_ENDS = dict(branch_continuation.END_STATUSES, not_found="no start of the continuation converged")


def runs(freq_hz, segment, f_min, f_max):
    """Runs of consecutive points inside [f_min, f_max] within one segment.

    Returns (piece per point, -1 outside the range; list of (first, last)
    index pairs).
    """
    # a point on an end of the range, to rounding, belongs to it
    inside = (freq_hz >= f_min * (1 - 1e-12)) & (freq_hz <= f_max * (1 + 1e-12))
    piece = np.full(freq_hz.size, -1)
    bounds, k = [], -1
    for i in np.flatnonzero(inside):
        if not bounds or i != bounds[-1][1] + 1 or segment[i] != segment[i - 1]:
            bounds.append([i, i])
            k += 1
        bounds[-1][1] = i
        piece[i] = k
    return piece, [tuple(b) for b in bounds]


def pieces_table(amplitude_Nm, method, freq_hz, segment, segment_ends, f_min, f_max):
    """Rows of nfr_pieces.csv for one branch, and each point's piece.

    ``segment_ends[s]`` = (from_end, to_end) of segment s (a run of the
    computed curve), the status where the curve itself stops.
    """
    piece, bounds = runs(freq_hz, segment, f_min, f_max)
    rows = []
    for k, (a, b) in enumerate(bounds):
        s = segment[a]
        # a run that the curve continues beyond stops at an end of the sweep range
        start = segment_ends[s][0] if a == 0 or segment[a - 1] != s else "range_end"
        stop = segment_ends[s][1] if b == freq_hz.size - 1 or segment[b + 1] != s else "range_end"
        rows.append((amplitude_Nm, method, k, b - a + 1, freq_hz[a], start, freq_hz[b], stop, ""))
    return piece, rows


def _along_curve(*parts):
    """(phi, A, kind, segment) of several point sets, merged in order along the curve."""
    phi, A, kind, segment = (np.concatenate(columns) for columns in zip(*parts))
    order = np.lexsort((phi, segment))
    return phi[order], A[order], kind[order], segment[order].astype(int)


def _points(phi, A, kind, segment):
    return (
        np.asarray(phi, dtype=float),
        np.asarray(A, dtype=float),
        np.asarray(kind, dtype=object),
        np.asarray(segment, dtype=int),
    )


def first_harmonic_rows(params, law_name, amplitude_Nm):
    """Columns of one DF balance branch, in phase order, folds and range limits inserted."""
    J, D = params.actuator.J_act, params.actuator.D_act
    exp = params.experiment
    law = describing_function.df_law(params.nsee, law_name)
    curve, folds, limits = first_harmonic.response_curve(law, J, D, amplitude_Nm)
    # a fold belongs to the piece of the point after it; a range limit closes the piece it ends, or opens the one it begins
    fold_piece = curve["piece"][np.searchsorted(curve["phi"], [f.phi for f in folds])]
    limit_piece = [int(curve["piece"][np.searchsorted(curve["phi"], x.phi) - (x.kind == "leaves")]) for x in limits]
    phi, A, kind, segment = _along_curve(
        _points(curve["phi"], curve["A"], [""] * curve["phi"].size, curve["piece"]),
        _points([f.phi for f in folds], [f.A for f in folds], [f.kind for f in folds], fold_piece),
        _points([x.phi for x in limits], [x.A for x in limits], [""] * len(limits), limit_piece),
    )
    # the points where the curve crosses an end of the sweep range, so that its pieces end there
    omega = first_harmonic.frequency(J, D, amplitude_Nm, A, phi)
    cross = [
        (i, w)
        for w in (2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz)
        for i in np.flatnonzero((np.sign(omega[:-1] - w) != np.sign(omega[1:] - w)) & (segment[:-1] == segment[1:]))
    ]
    at = [
        first_harmonic.phase_at_frequency(law, J, D, amplitude_Nm, w, phi[i], phi[i + 1], A[i : i + 2])
        for i, w in cross
    ]
    # a crossing whose bracket leaves the static range is not inserted: the piece ends at its last sample inside the range
    cross, at = [c for c, p in zip(cross, at) if p is not None], [p for p in at if p is not None]
    A_at = first_harmonic.amplitude_at_phase(law, J, D, amplitude_Nm, np.array(at))
    phi, A, kind, segment = _along_curve(
        (phi, A, kind, segment), _points(at, A_at, [""] * len(at), [segment[i] for i, _ in cross])
    )
    omega = first_harmonic.frequency(J, D, amplitude_Nm, A, phi)
    f = omega / (2 * np.pi)
    # each segment of the curve ends where it meets the static range's end, or runs off to omega -> 0 or inf
    n_seg = int(segment.max()) + 1 if segment.size else 0
    ends = [["range_end", "range_end"] for _ in range(n_seg)]
    for x, s in zip(limits, limit_piece):
        ends[s][1 if x.kind == "leaves" else 0] = "torque_peak"
    piece, rows = pieces_table(
        float(amplitude_Nm), law.name, f, segment, ends, exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz
    )
    keep = piece >= 0
    A, omega, kind, piece = A[keep], omega[keep], kind[keep], piece[keep]
    n = A.size
    res = np.abs(first_harmonic.residual(law, J, D, amplitude_Nm, A, omega))
    return dict(
        method=np.full(n, law.name),
        amplitude_Nm=np.full(n, float(amplitude_Nm)),
        piece=piece,
        freq_Hz=omega / (2 * np.pi),
        gain_dB=20 * np.log10(first_harmonic.gain(law, amplitude_Nm, A)),
        deflection_rad=A,
        stable=_stable(first_harmonic.stability_determinant(law, J, D, A, omega) > 0, kind),
        fold=kind.astype(str),
        harmonics=np.ones(n, dtype=int),
        residual=res,
        omitted=np.full(n, np.nan),
        critical_multiplier=np.full(n, np.nan),
        mean_stiffness_Nm_per_rad=np.full(n, np.nan),
        status=harmonic_balance.point_status(res, np.zeros(n)),
    ), rows or [
        _not_found(amplitude_Nm, law.name, "no point of the balance lies inside the sweep range and the static range")
    ]


def _stable(criterion, fold):
    """ "true" where the criterion holds, and at a fold: it closes the stable branch it ends.

    At a fold the critical multiplier is 1 and the slow flow's determinant
    0, so their sign there is rounding; the other multiplier is inside the
    unit circle (their product is exp(-D T / J) < 1; the slow flow's trace
    is -2 D / J), so one side of every fold is stable.
    """
    return np.where(criterion | (fold != ""), "true", "false")


def _not_found(amplitude_Nm, method, note):
    return (float(amplitude_Nm), method, 0, 0, np.nan, "not_found", np.nan, "not_found", note)


def multiharmonic_rows(params, amplitude_Nm):
    """Columns of the multi-harmonic branch, along the curve, folds inserted."""
    J, D = params.actuator.J_act, params.actuator.D_act
    exp = params.experiment
    b = branch_continuation.branch(
        params.nsee, J, D, amplitude_Nm, 2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz
    )
    note = "; ".join(b.failures)
    X, omega = list(b.coefficients), list(b.omega)
    H, kind, segment = list(b.harmonics), [""] * len(X), list(b.piece)
    for f in reversed(b.folds):  # insert from the end so that indices stay valid
        at = f["index"] + 1
        X.insert(at, f["coefficients"])
        omega.insert(at, f["omega"])
        H.insert(at, f["harmonics"])
        kind.insert(at, f["kind"])
        segment.insert(at, segment[at - 1])
    X, omega, segment = (
        np.array(X).reshape(len(X), b.coefficients.shape[1]),
        np.array(omega),
        np.array(segment, dtype=int),
    )
    problem = b.problem
    # how each traced piece ends: at a frequency end of the range, or where the continuation stopped
    ends = [["range_end", e["status"]] if e["start"] == "low" else [e["status"], "range_end"] for e in b.ends]
    f = omega / (2 * np.pi)
    # harmonic balance pieces may dip below f_min at superharmonic folds: keep those points
    piece, rows = pieces_table(float(amplitude_Nm), "multiharmonic", f, segment, ends, -np.inf, exp.sweep_freq_max_Hz)
    rows = [r[:-1] + (note,) for r in rows] or [_not_found(amplitude_Nm, "multiharmonic", note)]
    keep = piece >= 0
    X, omega, segment, piece = X[keep], omega[keep], segment[keep], piece[keep]
    H, kind = np.array(H, dtype=int)[keep], np.array(kind, dtype=object)[keep]
    # each point at its own truncation: the solver's residual, and what it leaves out
    residual = (
        np.array(
            [
                np.linalg.norm(harmonic_balance.residual(replace(problem, harmonics=int(h)), x[: 2 * h], w)[0])
                for h, x, w in zip(H, X, omega)
            ]
        )
        / amplitude_Nm
    )
    omitted = np.empty(H.size)
    for h in np.unique(H):
        omitted[H == h] = harmonic_balance.omitted_harmonics(replace(problem, harmonics=int(h)), X[H == h, : 2 * h])
    mu = floquet.floquet_multipliers(problem, X, omega) if omega.size else np.zeros((0, 2))
    # the multiplier of largest modulus; real whenever it is outside the unit circle
    # (a complex pair has modulus sqrt(exp(-D T / J)) < 1)
    critical = mu[np.arange(mu.shape[0]), np.argmax(np.abs(mu), axis=1)].real
    n = omega.size
    gain, deflection, k_mean = orbit_measures.orbit_measures(problem, X)
    return (
        dict(
            method=np.full(n, "multiharmonic"),
            amplitude_Nm=np.full(n, float(amplitude_Nm)),
            piece=piece,
            freq_Hz=omega / (2 * np.pi),
            gain_dB=20 * np.log10(gain),
            deflection_rad=deflection,
            stable=_stable(np.abs(critical) < 1, kind),
            fold=kind.astype(str),
            harmonics=H,
            residual=residual,
            omitted=omitted,
            critical_multiplier=critical,
            mean_stiffness_Nm_per_rad=k_mean,
            status=harmonic_balance.point_status(residual, omitted),
        ),
        rows,
        dict(
            bifurcation_points=floquet.bifurcation_records(problem, X, omega, H, kind, piece, critical),
            zero_db_points=zero_db_points(problem, amplitude_Nm, X, omega, H),
        ),
    )


def zero_db_points(problem, amplitude_Nm, X, omega, H):
    """The two orbits either side of the branch's last 0 dB crossing along the curve, as records (none if it has none).

    Returns
    -------
    list of dict
        amplitude_Nm, freq_Hz, harmonics (the larger of the two) and
        coefficients [rad] of each.
    """
    g = orbit_measures.gain_rms(problem, X) - 1 if omega.size else np.zeros(0)
    cross = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)
    if not cross.size:
        return []
    k = cross[-1]
    h = int(max(H[k], H[k + 1]))
    return [
        dict(
            amplitude_Nm=float(amplitude_Nm),
            freq_Hz=float(omega[i] / (2 * np.pi)),
            harmonics=h,
            coefficients=X[i, : 2 * h].tolist(),
        )
        for i in (k, k + 1)
    ]


def build(params):
    parts, pieces, orbits = [], [], dict(bifurcation_points=[], zero_db_points=[])
    for a in params.experiment.torque_amplitudes_Nm:
        columns, rows, points = multiharmonic_rows(params, a)
        for c, r in (
            first_harmonic_rows(params, "maclaurin", a),
            first_harmonic_rows(params, "exact", a),
            (columns, rows),
        ):
            parts.append(c)
            pieces += r
        for key in orbits:
            orbits[key] += points[key]
    columns = {k: np.concatenate([p[k] for p in parts]) for k in COLUMNS}
    table = {
        k: np.array([r[i] for r in pieces], dtype=float if k in ("amplitude_Nm", "from_Hz", "to_Hz") else object)
        for i, k in enumerate(PIECE_COLUMNS)
    }
    for k in ("piece", "points"):
        table[k] = table[k].astype(int)
    for k in ("method", "from_end", "to_end", "note"):
        table[k] = table[k].astype(str)
    return {
        "nfr_branches.csv": stage.csv_text(columns),
        "nfr_pieces.csv": stage.csv_text(table),
        "nfr_orbits.json": json.dumps(orbits, indent=1) + "\n",
    }


if __name__ == "__main__":
    stage.main(build)
