"""Stage: the bifurcation points of the steady state, checked by shooting (beyond the paper).

For every bifurcation point of the multi-harmonic branches
(nfr_orbits.json's bifurcation points: the folds, where a Floquet multiplier is +1 with a
turn in omega, and the symmetry-breaking and period-doubling points, +1 or
-1 away from a fold) and of the asymmetric families born at the
symmetry-breaking points (asymmetric_orbits.json) and of the subharmonic
families (subharmonic_orbits.json, over their nu input periods), the critical multiplier of the harmonic balance (RK4
on Hill's equation along the balance's orbit, pipeline.solvers.harmonic_balance)
against the one by shooting (the exact model and its variational equation
by DOP853, pipeline.solvers.shooting), and how well the balance's orbit closes
in the exact model over one period. They agree where the two multipliers
differ by at most MULTIPLIER_ATOL.

Writes ``bifurcations.csv``.
"""

import numpy as np

from pipeline.build import stage
from pipeline.solvers import orbit_families, orbit_measures, shooting

WRITES = {
    "bifurcations.csv": "beyond the paper: every bifurcation point of the multi-harmonic branches, the asymmetric and the subharmonic families (`family`: `symmetric`, `asymmetric`, `subharmonic_1_nu`; `kind`: `jump_down`, `jump_up` folds; `symmetry_breaking`, `period_doubling` where the critical Floquet multiplier crosses +1 or -1 away from a fold), per amplitude: `freq_Hz`, `harmonics`, the critical multiplier by the harmonic balance (`multiplier_hb`, RK4 on Hill's equation) and by shooting (`multiplier_shooting`, DOP853 at rtol 1e-11 on the exact model and its variational equation), their `difference`, the balance orbit's `closure` in the exact model after one period (relative), and `status` (`agree`: within 1e-5; `disagree`; `not_located`: the crossing could not be refined, the nearer branch point is given)",
}
READS = ("nfr_orbits.json", "asymmetric_orbits.json", "subharmonic_orbits.json")

MULTIPLIER_ATOL = 1e-5  # |mu_hb - mu_shooting| where the two agree
COLUMNS = (
    "amplitude_Nm",
    "family",
    "kind",
    "freq_Hz",
    "harmonics",
    "multiplier_hb",
    "multiplier_shooting",
    "difference",
    "closure",
    "status",
)


def family_name(point):
    """The bifurcations.csv family of a record: symmetric, asymmetric or subharmonic_1_nu."""
    nu = point.get("nu", 1)
    return f"subharmonic_1_{nu}" if nu > 1 else ("symmetric" if point.get("symmetric", True) else "asymmetric")


def check(params, point):
    """One row of bifurcations.csv: the point's multiplier by shooting over its nu input periods, against the balance's."""
    problem, x, Omega = orbit_families.from_record(params, point)
    nu = problem.forcing_order
    theta0, v0 = (float(c[0]) for c in orbit_measures.initial_state(problem, x[None], Omega))
    M, end = shooting.monodromy(params.nsee, problem.J, problem.D, problem.A_tau, nu * Omega, theta0, v0, periods=nu)
    mu = np.linalg.eigvals(M)
    shot = float(np.real(mu[np.argmax(np.abs(mu))]))
    size = float(orbit_measures.deflection_amplitude(problem, x[None])[0])
    closure = float(np.hypot(end[0] - theta0, (end[1] - v0) / Omega) / size)
    difference = shot - point["multiplier"]
    status = "not_located" if not point["located"] else ("agree" if abs(difference) <= MULTIPLIER_ATOL else "disagree")
    return (
        point["amplitude_Nm"],
        family_name(point),
        point["kind"],
        point["freq_Hz"],
        point["harmonics"],
        point["multiplier"],
        shot,
        difference,
        closure,
        status,
    )


def build(params, results):
    rows = [check(params, p) for orbits in stage.read_inputs(results, *READS) for p in orbits["bifurcation_points"]]
    table = (
        {k: np.array([r[i] for r in rows]) for i, k in enumerate(COLUMNS)}
        if rows
        else {k: np.zeros(0) for k in COLUMNS}
    )
    return {"bifurcations.csv": stage.csv_text(table)}


if __name__ == "__main__":
    stage.main(build)
