"""Stage: the bifurcation points of the steady state, checked by shooting (beyond the paper).

For every bifurcation point of the multi-harmonic branches
(nfr_orbits.json's bifurcation points: the folds, where a Floquet multiplier is +1 with a
turn in omega, and the symmetry-breaking and period-doubling points, +1 or
-1 away from a fold) and of the asymmetric families born at the
symmetry-breaking points (asymmetric_orbits.json), the critical multiplier of the harmonic balance (RK4
on Hill's equation along the balance's orbit, pipeline.multiharmonic)
against the one by shooting (the exact model and its variational equation
by solve_ivp, pipeline.shooting), and how well the balance's orbit closes
in the exact model over one period. They agree where the two multipliers
differ by at most MULTIPLIER_ATOL.

Writes ``bifurcations.csv``.
"""

import numpy as np

from pipeline import multiharmonic, shooting, stage

WRITES = {
    "bifurcations.csv": "beyond the paper: every bifurcation point of the multi-harmonic branches and of the asymmetric families (`family`: `symmetric`, `asymmetric`; `kind`: `jump_down`, `jump_up` folds; `symmetry_breaking`, `period_doubling` where the critical Floquet multiplier crosses +1 or -1 away from a fold), per amplitude: `freq_Hz`, `harmonics`, the critical multiplier by the harmonic balance (`multiplier_hb`, RK4 on Hill's equation) and by shooting (`multiplier_shooting`, solve_ivp DOP853 at rtol 1e-11 on the exact model and its variational equation), their `difference`, the balance orbit's `closure` in the exact model after one period (relative), and `status` (`agree`: within 1e-5; `disagree`; `not_located`: the crossing could not be refined, the nearer branch point is given)",
}
READS = ("nfr_orbits.json", "asymmetric_orbits.json")

MULTIPLIER_ATOL = 1e-5  # |mu_hb - mu_shooting| where the two agree
COLUMNS = ("amplitude_Nm", "family", "kind", "freq_Hz", "harmonics", "multiplier_hb", "multiplier_shooting", "difference", "closure", "status")


def check(params, point):
    """One row of bifurcations.csv: the point's multiplier by shooting, against the balance's."""
    J, D = params.actuator.J_act, params.actuator.D_act
    x = np.array(point["coefficients"])
    omega = 2 * np.pi * point["freq_Hz"]
    symmetric = point.get("symmetric", True)
    problem = multiharmonic.Problem(params.nsee, J, D, point["amplitude_Nm"], point["harmonics"], 1.0, 1.0, symmetric=symmetric)
    theta0, v0 = (float(c[0]) for c in multiharmonic.initial_state(problem, x[None], omega))
    M, end = shooting.monodromy(params.nsee, J, D, point["amplitude_Nm"], omega, theta0, v0)
    mu = np.linalg.eigvals(M)
    shot = float(np.real(mu[np.argmax(np.abs(mu))]))
    size = float(multiharmonic.deflection_amplitude(problem, x[None])[0])
    closure = float(np.hypot(end[0] - theta0, (end[1] - v0) / omega) / size)
    difference = shot - point["multiplier"]
    status = "not_located" if not point["located"] else ("agree" if abs(difference) <= MULTIPLIER_ATOL else "disagree")
    return (point["amplitude_Nm"], "symmetric" if symmetric else "asymmetric", point["kind"], point["freq_Hz"], point["harmonics"], point["multiplier"], shot, difference, closure, status)


def build(params, results):
    symmetric, asymmetric = stage.read_inputs(results, *READS)
    rows = [check(params, p) for p in symmetric["bifurcation_points"] + asymmetric["bifurcation_points"]]
    table = {k: np.array([r[i] for r in rows]) for i, k in enumerate(COLUMNS)} if rows else {k: np.zeros(0) for k in COLUMNS}
    return {"bifurcations.csv": stage.csv_text(table)}


if __name__ == "__main__":
    stage.main(build)
