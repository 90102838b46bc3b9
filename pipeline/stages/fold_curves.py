"""Stage: the folds and the 0 dB bandwidths as continuous curves in torque amplitude (beyond the paper).

Table II and nfr.md give the folds and bandwidths at the params file's
torque amplitudes only. Here they are curves over A_tau, from near zero up
to the largest params amplitude A_max:

- the DF balances (df_maclaurin, df_exact): the fold curve and its cusps
  in closed form (pipeline.solvers.df_fold_curves.fold_curve, cusps), and the
  bandwidths of first_harmonic.bandwidths at each amplitude of the grid;
- the multi-harmonic balance of the exact model: the resonance's fold
  curve by two-parameter continuation (pipeline.solvers.two_parameter), started at
  the jump-down fold of highest gain at the largest amplitude that has
  one (nfr_orbits.json, from the branches of nfr_branches.py), down through the cusp where hysteresis begins and back up as the
  jump-up fold; and the 0 dB point's curve, likewise. At each amplitude
  of the grid the curves are polished at that A_tau, and the bandwidths
  follow first_harmonic.bandwidths' rule: the 0 dB point if it is stable
  (its Floquet multipliers), else the jump-up fold (guaranteed) and the
  jump-down fold (best case).

Writes ``fold_curves.csv`` and ``bandwidth_curves.csv``.
"""

from dataclasses import replace

import numpy as np

from pipeline.build import stage
from pipeline.model import describing_function
from pipeline.model.describing_function import amplitude_from_torque
from pipeline.model.result_names import BRANCH_METHODS
from pipeline.solvers import (
    df_fold_curves,
    first_harmonic,
    floquet,
    harmonic_balance,
    orbit_measures,
    two_parameter,
)

WRITES = {
    "fold_curves.csv": "beyond the paper: per balance (`method`), the folds of the main resonance as curves in torque amplitude `amplitude_Nm` and `freq_Hz` (`kind`: `jump_down`, `jump_up`, and `cusp` where they meet and hysteresis begins), with `deflection_rad`, `harmonics`, `residual` (of the balance, over A_tau), `omitted` (multi-harmonic: the largest omitted harmonic over A_tau) and `status` (`ok`; `truncated`: omitted harmonics above tolerance; `residual`: the residual above 1e-9; for a balance with no fold: one row `no_fold`)",
    "bandwidth_curves.csv": "beyond the paper: the guaranteed and best-case steady-state 0 dB bandwidths as curves over torque amplitude (geometric from 1e-3 A_max to the largest params amplitude A_max, and each params amplitude: `point` `grid` or `params`), per balance: `guaranteed_Hz`, `best_case_Hz` and `zero_db_Hz` (the 0 dB point, with `zero_db_stable`), each with its status (`*_status`: `found`; `no_crossing`: the gain never rises above 0 dB and falls back; `above_range`: at the largest amplitude the multi-harmonic branch has no 0 dB crossing inside the sweep range (nor at any amplitude, where the curve could not start: it starts at the largest params amplitude that has one and runs down); `no_fold_curve`: the 0 dB point is unstable and the fold curve followed (the jump-down fold of highest gain at the largest amplitude that has one, and its jump-up branch) does not reach that amplitude or does not bracket the point; `not_traced`: the continuation did not reach it, or the amplitude lies between the curve's start and the largest amplitude)",
}
READS = ("nfr_orbits.json",)

RESIDUAL_TOL = harmonic_balance.RESIDUAL_TOL  # a fold's, as nfr_branches.csv's
GRID_POINTS = 61
GRID_FROM = 1e-3  # of the largest params amplitude
DF_FOLD_POINTS = 400  # deflection amplitudes of the DF fold curves, up to the torque peak


def _df_rows(params, law, c):
    """fold_curves.csv rows of one DF balance, from its fold curve c."""
    J, D = params.actuator.J_act, params.actuator.D_act
    A_max = max(params.experiment.torque_amplitudes_Nm)
    keep = c["A_tau"] <= A_max
    kind, A_tau, omega, A = c["kind"][keep], c["A_tau"][keep], c["omega"][keep], c["A"][keep]
    residual = np.abs(first_harmonic.residual(law, J, D, A_tau, A, omega))
    rows = [
        (law.name, k, t, w / (2 * np.pi), a, 1, r, np.nan, "ok" if r <= RESIDUAL_TOL else "residual")
        for k, t, w, a, r in zip(kind, A_tau, omega, A, residual)
    ]
    return rows or [(law.name, "no_fold", np.nan, np.nan, np.nan, 1, np.nan, np.nan, "no_fold")]


def _main_fold(params, orbits):
    """The resonance's jump-down fold to follow (a record of nfr_orbits.json), or None.

    At the largest amplitude where a jump-down fold lies above the branch's
    last 0 dB crossing, the lowest such fold: the one whose hysteresis band
    can hold the crossing. Without one, the jump-down fold of highest gain
    at the largest amplitude that has one.
    """
    down = [p for p in orbits["bifurcation_points"] if p["kind"] == "jump_down"]
    if not down:
        return None
    zero = {}
    for p in orbits["zero_db_points"]:
        zero[p["amplitude_Nm"]] = max(zero.get(p["amplitude_Nm"], -np.inf), p["freq_Hz"])
    above = [p for p in down if p["freq_Hz"] > zero.get(p["amplitude_Nm"], np.inf)]
    if above:
        top = max(p["amplitude_Nm"] for p in above)
        return min((p for p in above if p["amplitude_Nm"] == top), key=lambda p: p["freq_Hz"])
    top = max(p["amplitude_Nm"] for p in down)
    down = [p for p in down if p["amplitude_Nm"] == top]
    gains = [float(orbit_measures.gain_rms(_problem(params, p), np.array([p["coefficients"]]))[0]) for p in down]
    return down[int(np.argmax(gains))]


def _problem(params, point):
    """The multi-harmonic Problem of a record of nfr_orbits.json (scaled as branch_continuation.branch scales)."""
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    x_ref = float(amplitude_from_torque(nsee.law("exact"), point["amplitude_Nm"]))
    return harmonic_balance.Problem(
        nsee, J, D, point["amplitude_Nm"], point["harmonics"], x_ref, 2 * np.pi * params.experiment.sweep_freq_max_Hz
    )


def _trace(system, y, A_max, omega_max):
    points, turns, _ = two_parameter.trace(system, y, -1.0, (0.0, A_max * (1 + 1e-9)), (0.0, omega_max))
    return np.array(points), turns


def _mh_curves(params, orbits):
    """The multi-harmonic fold curve (FoldSystem, points, turns), 0 dB curve (ZeroDbSystem, points, turns), each or None, and the status of amplitudes off the 0 dB curve.

    The 0 dB curve starts at the largest params amplitude whose branch
    crosses 0 dB inside the sweep range and runs down in amplitude; the
    status off it is a function of the amplitude: above the start,
    "above_range" at the largest amplitude's own crossing and "not_traced"
    between (the crossing may leave the range anywhere there).
    """
    exp = params.experiment
    A_max, omega_max = max(exp.torque_amplitudes_Nm), 2 * np.pi * 2 * exp.sweep_freq_max_Hz
    folds, zero = None, None
    fold = _main_fold(params, orbits)
    if fold is not None:
        system = two_parameter.FoldSystem(_problem(params, fold))
        y = two_parameter.polish(system, system.start(np.array(fold["coefficients"]), 2 * np.pi * fold["freq_Hz"]))
        folds = None if y is None else (system, *_trace(system, y, A_max, omega_max))
    # the 0 dB point of the largest amplitude's branch that has one, started from the orbit before its last crossing
    crossing = [p["amplitude_Nm"] for p in orbits["zero_db_points"]]
    a_start = max(crossing, default=-np.inf)
    top = [p for p in orbits["zero_db_points"] if p["amplitude_Nm"] == a_start]
    if top:
        system = two_parameter.ZeroDbSystem(_problem(params, top[0]))
        y0 = two_parameter.polish(
            system,
            np.concatenate(
                [
                    np.array(top[0]["coefficients"]) / system.p.x_ref,
                    [2 * np.pi * top[0]["freq_Hz"] / system.p.omega_ref, 1.0],
                ]
            ),
        )
        zero = None if y0 is None else (system, *_trace(system, y0, A_max, omega_max))
    # off the 0 dB curve: below its turn the gain never rises above 1 and falls back; with no curve
    # at all, the largest amplitude's branch has no 0 dB crossing inside the sweep range, or it did not start
    if zero is not None:
        below = "no_crossing" if zero[2] else "not_traced"
    else:
        below = "not_traced" if top else "above_range"

    def off(a):
        if a <= a_start * (1 + 1e-12):
            return below
        return "above_range" if a >= A_max * (1 - 1e-12) else "not_traced"

    return folds, zero, off


def _mh_rows(folds):
    """fold_curves.csv rows of the multi-harmonic fold curve."""
    if folds is None:
        return [("multiharmonic", "no_fold", np.nan, np.nan, np.nan, 0, np.nan, np.nan, "no_fold")]
    system, points, turns = folds
    p = system.p
    rows, kinds = [], ("jump_down", "jump_up")
    for i, y in enumerate(points):
        x, w, a = system.point(y)
        q = replace(p, A_tau=a)
        residual = np.linalg.norm(harmonic_balance.residual(q, x, w)[0]) / a
        omitted = harmonic_balance.omitted_harmonic(q, x)
        kind = "cusp" if i in turns else kinds[sum(t < i for t in turns) % 2]
        status = "ok" if omitted <= harmonic_balance.HB_RTOL else "truncated"
        rows.append(
            (
                "multiharmonic",
                kind,
                a,
                w / (2 * np.pi),
                float(orbit_measures.deflection_amplitude(p, x[None])[0]),
                p.harmonics,
                residual,
                omitted,
                status,
            )
        )
    return rows


def _on_curve(system, points, lo, hi, a):
    """The point of a curve's run points[lo:hi] (monotone in A_tau) at A_tau = a, polished; or None."""
    if hi - lo < 2:
        return None
    A = np.array([system.point(y)[2] for y in points[lo:hi]])
    order = np.argsort(A)
    if not (A[order[0]] <= a <= A[order[-1]]):
        return None
    y = np.array([np.interp(a, A[order], points[lo:hi][order, j]) for j in range(points.shape[1])])
    y[-1] = a / system.A_ref
    return two_parameter.polish(system, y)


def _mh_bandwidths(folds, zero, off, grid):
    """(guaranteed, best, zero_db, stable, status) per amplitude of the grid, multi-harmonic balance [rad/s]; ``off(a)`` the status off the 0 dB curve."""
    if zero is None:
        return [(np.nan, np.nan, np.nan, "", off(a)) for a in grid]
    zsys, zpts, zturns = zero
    zero_run = (0, zturns[0] + 1 if zturns else len(zpts))
    if folds is not None:
        fsys, fpts, fturns = folds
        down_run = (0, fturns[0] + 1 if fturns else len(fpts))
        up_run = (fturns[0], fturns[1] + 1 if len(fturns) > 1 else len(fpts)) if fturns else (0, 0)
    out = []
    for a in grid:
        z = _on_curve(zsys, zpts, *zero_run, a)
        if z is None:
            out.append((np.nan, np.nan, np.nan, "", off(a)))
            continue
        x, w0, _ = zsys.point(z)
        mu = floquet.floquet_multipliers(zsys.p, x[None], np.array([w0]))[0]
        if np.all(np.abs(mu) < 1):
            out.append((w0, w0, w0, "true", "found"))
            continue
        d = u = None
        if folds is not None:
            d, u = _on_curve(fsys, fpts, *down_run, a), _on_curve(fsys, fpts, *up_run, a)
        w_up, w_down = (None, None) if d is None or u is None else (fsys.point(u)[1], fsys.point(d)[1])
        if (
            w_up is None or not w_up <= w0 <= w_down
        ):  # the fold curve followed is not the one whose band holds this 0 dB point
            out.append((np.nan, np.nan, w0, "false", "no_fold_curve"))
            continue
        out.append((w_up, w_down, w0, "false", "found"))
    return out


def _df_bandwidths(law, J, D, a, curve):
    """(guaranteed, best, zero_db, stable, status) of a DF balance at A_tau = a [rad/s], by first_harmonic.bandwidths' rule."""
    zero = first_harmonic.zero_db_point(law, J, D, a)
    if zero is None:
        return np.nan, np.nan, np.nan, "", "no_crossing"
    _, A_T, omega_0 = zero
    if first_harmonic.stability_determinant(law, J, D, np.array([A_T]), np.array([omega_0]))[0] > 0:
        return omega_0, omega_0, omega_0, "true", "found"
    down, up = df_fold_curves.folds_at(law, J, D, a, curve)
    return up, down, omega_0, "false", "found" if np.isfinite(up) and np.isfinite(down) else "no_fold_curve"


def _df_amplitudes(law):
    """The deflection amplitudes [rad] the DF fold curves are sampled at."""
    return np.geomspace(1e-3, 1.0, DF_FOLD_POINTS) * law.A_max


def build(params, results):
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    amps = np.array(params.experiment.torque_amplitudes_Nm, dtype=float)
    (orbits,) = stage.read_inputs(results, *READS)
    folds, zero, off = _mh_curves(params, orbits)
    # each DF balance's fold curve, once: its rows and every amplitude's folds come from it
    df_laws = {law.name: law for law in (describing_function.df_law(nsee, name) for name in ("maclaurin", "exact"))}
    df_curves = {name: df_fold_curves.fold_curve(law, J, D, _df_amplitudes(law)) for name, law in df_laws.items()}
    rows = [r for name, law in df_laws.items() for r in _df_rows(params, law, df_curves[name])] + _mh_rows(folds)
    names = (
        "method",
        "kind",
        "amplitude_Nm",
        "freq_Hz",
        "deflection_rad",
        "harmonics",
        "residual",
        "omitted",
        "status",
    )
    fold_csv = stage.csv_text({k: np.array([r[i] for r in rows]) for i, k in enumerate(names)})

    grid = np.concatenate([np.geomspace(GRID_FROM, 1.0, GRID_POINTS) * amps.max(), amps])
    point = np.array(["grid"] * GRID_POINTS + ["params"] * amps.size)
    order = np.argsort(grid, kind="stable")
    grid, point = grid[order], point[order]
    hz = 1 / (2 * np.pi)
    table = {
        k: []
        for k in (
            "method",
            "point",
            "amplitude_Nm",
            "guaranteed_Hz",
            "guaranteed_status",
            "best_case_Hz",
            "best_case_status",
            "zero_db_Hz",
            "zero_db_status",
            "zero_db_stable",
        )
    }
    for method in BRANCH_METHODS:
        values = (
            _mh_bandwidths(folds, zero, off, grid)
            if method == "multiharmonic"
            else [_df_bandwidths(df_laws[method], J, D, a, df_curves[method]) for a in grid]
        )
        for a, pt, (g, b, z, stable, status) in zip(grid, point, values):
            zero_status = "found" if np.isfinite(z) else status
            for k, v in zip(table, (method, pt, a, g * hz, status, b * hz, status, z * hz, zero_status, stable)):
                table[k].append(v)
    return {
        "fold_curves.csv": fold_csv,
        "bandwidth_curves.csv": stage.csv_text({k: np.array(v) for k, v in table.items()}),
    }


if __name__ == "__main__":
    stage.main(build)
