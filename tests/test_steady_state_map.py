"""Beyond the paper: the folds and bandwidths as curves in torque amplitude (issue 16, item 2).

The fold curves, their cusp (where hysteresis begins) and the continuous
0 dB bandwidths, each checked against an independent computation: the
one-parameter branches at fixed amplitude (first_harmonic.response_curve,
multiharmonic.branch), finite differences of the extended system, and the
bandwidths read at the params amplitudes (nfr.py).
"""

from dataclasses import replace

import numpy as np
import pytest

from pipeline.build.stage import read_columns
from pipeline.model import describing_function
from pipeline.solvers import branch_continuation, df_fold_curves, floquet, harmonic_balance, orbit_measures
from pipeline.solvers import first_harmonic as fh
from pipeline.solvers import two_parameter as tp


@pytest.fixture(scope="module")
def jd(paper):
    return paper.actuator.J_act, paper.actuator.D_act


def _grid(law):
    return np.geomspace(1e-3, 1.0, 400) * law.A_max


@pytest.mark.parametrize("law_name", ["maclaurin", "exact"])
def test_df_fold_curve_passes_through_every_branchs_folds(paper, jd, law_name):
    # the closed form against the folds response_curve finds by Brent along each branch
    law = describing_function.df_law(paper.nsee, law_name)
    A_c = df_fold_curves.cusps(law, *jd, _grid(law))
    main = min(A_c, key=lambda c: c[1])
    for A_tau in np.concatenate([main[1] * np.array([1.001, 1.05, 1.5]), [1.0, 7.0, 15.0]]):
        _, folds, _ = fh.response_curve(law, *jd, A_tau)
        by_kind = {f.kind: f.omega for f in folds}
        down, up = df_fold_curves.folds_at(law, *jd, A_tau, df_fold_curves.fold_curve(law, *jd, _grid(law)))
        assert down == pytest.approx(by_kind["jump_down"], rel=1e-12) and up == pytest.approx(
            by_kind["jump_up"], rel=1e-12
        ), A_tau


@pytest.mark.parametrize("law_name", ["maclaurin", "exact"])
def test_df_hysteresis_begins_at_the_cusp(paper, jd, law_name):
    # below the cusp's amplitude the branch has no fold; just above, two, close to the cusp's frequency
    law = describing_function.df_law(paper.nsee, law_name)
    _, A_tau, omega = min(df_fold_curves.cusps(law, *jd, _grid(law)), key=lambda c: c[1])
    assert fh.response_curve(law, *jd, A_tau * 0.999, fh.phase_grid(4001))[1] == []
    folds = fh.response_curve(law, *jd, A_tau * 1.001, fh.phase_grid(4001))[1]
    assert sorted(f.kind for f in folds) == ["jump_down", "jump_up"]
    assert all(abs(f.omega / omega - 1) < 1e-2 for f in folds)


@pytest.fixture(scope="module")
def fold_gap():
    # issue 32's long-bar actuator: the exact DF's fold roots have a gap near A = 1.36 rad, narrower than the grid's step
    import actuator_space

    from pipeline.model import params
    from pipeline.stages import fold_curves

    p = params.parse(actuator_space.issue_toml_text("fold_gap"))
    law = describing_function.df_law(p.nsee, "exact")
    # the fold_curves stage's sampling of A, where the gap falls between two samples
    return law, (p.actuator.J_act, p.actuator.D_act), np.geomspace(1e-3, 1.0, fold_curves.DF_FOLD_POINTS) * law.A_max


def test_df_fold_curve_does_not_bridge_a_gap_between_samples(fold_gap):
    # along each root's run, the discriminant sampled 200 times between neighbours (independently of the
    # code's refinement) stays >= 0: the curve joins no two pieces across a gap
    law, jd, grid = fold_gap
    c = df_fold_curves.fold_curve(law, *jd, grid)
    for i in range(c["A"].size - 1):
        if c["root"][i] != c["root"][i + 1] or c["kind"][i] == "cusp" or c["kind"][i + 1] == "cusp":
            continue
        between = np.linspace(c["A"][i], c["A"][i + 1], 200)
        assert df_fold_curves.fold_roots(law, *jd, between)["discriminant"].min() >= 0, (c["A"][i], c["A"][i + 1])


def test_df_folds_at_every_amplitude_are_the_branchs_or_none(fold_gap):
    # fold_curves' torque amplitudes: folds_at never raises, and each fold it gives is one response_curve finds along
    # the branch at that amplitude (Brent on the phase, a second route)
    from pipeline.stages import fold_curves

    law, jd, grid = fold_gap
    c = df_fold_curves.fold_curve(law, *jd, grid)
    found = 0
    for A_tau in np.geomspace(fold_curves.GRID_FROM, 1.0, fold_curves.GRID_POINTS) * 4.42:
        down, up = df_fold_curves.folds_at(law, *jd, A_tau, c)
        _, folds, _ = fh.response_curve(law, *jd, A_tau)
        for kind, omega in (("jump_down", down), ("jump_up", up)):
            if np.isfinite(omega):
                found += 1
                assert min(abs(f.omega / omega - 1) for f in folds if f.kind == kind) < 1e-6, (A_tau, kind)
    assert found > 30


@pytest.fixture(scope="module")
def fold15(paper, jd):
    b = branch_continuation.branch(paper.nsee, *jd, 15.0, 2 * np.pi * 1.0, 2 * np.pi * 40.0)
    f = max((f for f in b.folds if f["kind"] == "jump_down"), key=lambda f: f["omega"])
    system = tp.FoldSystem(replace(b.problem, harmonics=f["harmonics"]))
    return system, tp.polish(system, system.start(f["coefficients"][: 2 * f["harmonics"]], f["omega"]))


def test_extended_systems_jacobians_are_their_derivatives(fold15):
    # central differences of the fold system and of the 0 dB system, every column
    system, y = fold15
    zero = tp.ZeroDbSystem(system.p)
    n = system.n
    y_zero = np.concatenate([y[:n], y[2 * n :]])
    for sys_, point in ((system, y), (zero, y_zero)):
        _, G = sys_(point)
        h = 1e-7
        fd = np.column_stack([(sys_(point + h * e)[0] - sys_(point - h * e)[0]) / (2 * h) for e in np.eye(point.size)])
        np.testing.assert_allclose(G, fd, rtol=0, atol=1e-6 * np.abs(G).max())


def test_multiharmonic_hysteresis_begins_at_the_cusp(reference, paper, jd):
    # the cusp of the traced fold curve, against the one-parameter branches just below and above it
    c = read_columns(reference / "results" / "fold_curves.csv")
    cusp = np.flatnonzero((c["method"] == "multiharmonic") & (c["kind"] == "cusp"))
    assert cusp.size == 1
    A_tau, f = c["amplitude_Nm"][cusp[0]], c["freq_Hz"][cusp[0]]
    near = (2 * np.pi * 0.8 * f, 2 * np.pi * 1.2 * f)
    assert branch_continuation.branch(paper.nsee, *jd, 0.97 * A_tau, *near).folds == []
    above = branch_continuation.branch(paper.nsee, *jd, 1.03 * A_tau, *near).folds
    assert sorted(x["kind"] for x in above) == ["jump_down", "jump_up"]


def test_continuous_bandwidths_meet_the_params_amplitudes_readings(reference):
    # bandwidth.csv reads the stable branches on a 0.01 Hz grid: the curves' values lie in that grid step
    curves = read_columns(reference / "results" / "bandwidth_curves.csv")
    table = read_columns(reference / "results" / "bandwidth.csv")
    at = curves["point"] == "params"
    for method, a, g, b in zip(table["method"], table["amplitude_Nm"], table["guaranteed_Hz"], table["best_case_Hz"]):
        row = np.flatnonzero(at & (curves["method"] == method) & (curves["amplitude_Nm"] == a))
        assert row.size == 1, (method, a)
        for read, exact in ((g, curves["guaranteed_Hz"][row[0]]), (b, curves["best_case_Hz"][row[0]])):
            assert read - 1e-9 <= exact < read + 0.01 + 1e-9, (method, a, read, exact)


def test_shooting_and_harmonic_balance_agree_at_every_bifurcation(reference):
    # bifurcations.csv: at each fold and symmetry-breaking point of the paper's actuator, the critical
    # multiplier by DOP853 on the exact model (pipeline.solvers.shooting) within 1e-5 of the balance's, and
    # +1 to that tolerance (a bifurcation, not a point near one)
    c = read_columns(reference / "results" / "bifurcations.csv")
    assert {"jump_down", "jump_up", "symmetry_breaking"} <= set(c["kind"])
    assert set(c["status"]) == {"agree"}
    assert np.max(np.abs(c["multiplier_shooting"] - c["multiplier_hb"])) <= 1e-5
    assert np.max(np.abs(np.abs(c["multiplier_shooting"]) - 1)) <= 1e-5
    assert np.max(c["closure"]) <= 1e-6


def test_a_symmetry_breaking_point_is_where_the_multiplier_crosses_one(paper, jd):
    # pipeline.solvers.floquet.critical_crossing between two orbits either side of the crossing
    b = branch_continuation.branch(paper.nsee, *jd, 15.0, 2 * np.pi * 8.0, 2 * np.pi * 12.0)
    mu = np.abs(floquet.floquet_multipliers(b.problem, b.coefficients, b.omega)).max(axis=1)
    i = np.flatnonzero((mu[:-1] - 1) * (mu[1:] - 1) < 0)[0]
    w, x, crit = floquet.critical_crossing(b.problem, b.coefficients[i : i + 2], b.omega[i : i + 2])
    assert abs(abs(crit) - 1) < 1e-9 and np.real(crit) > 0
    assert min(b.omega[i : i + 2]) <= w <= max(b.omega[i : i + 2])
    assert np.linalg.norm(harmonic_balance.residual(b.problem, x, w)[0]) <= 10 * branch_continuation.NEWTON_TOL * 15.0


@pytest.mark.parametrize("amplitude", [13.0, 15.0])
def test_every_settled_subharmonic_run_lies_on_the_stable_subharmonic_family(reference, paper, amplitude):
    # fa_phs.csv's from-rest runs that settle on a 1:3 orbit, each against the harmonic balance of the
    # 1:3 family (pipeline.solvers.subharmonic_orbits) solved at the run's own frequency from the nearest stable point
    from pipeline.solvers import subharmonic_orbits

    phs = read_columns(reference / "results" / "fa_phs.csv")
    runs = (phs["amplitude_Nm"] == amplitude) & (phs["steady_periods"] == 3) & (phs["settled"] == "true")
    assert runs.sum() >= 5
    f_runs = phs["freq_Hz"][runs]
    problem, x, Omega = subharmonic_orbits.from_time_domain(paper, amplitude, float(np.median(f_runs)), 3)
    fam = subharmonic_orbits.family(problem, x, Omega, (2 * np.pi / 3, 2 * np.pi * 40 / 3))
    assert fam["ends"] == ["closed"]  # an isola, bounded by two folds
    p, X = fam["problem"], fam["coefficients"]
    mu = np.abs(floquet.floquet_multipliers(p, X, fam["omega"])).max(axis=1)
    stable = np.flatnonzero(mu < 1)
    for f, gain in zip(f_runs, phs["gain_steady_dB"][runs]):
        i = stable[np.argmin(np.abs(3 * fam["omega"][stable] / (2 * np.pi) - f))]
        xf = harmonic_balance.solve_fixed_frequency(p, X[i], 2 * np.pi * f / 3)
        assert np.abs(floquet.floquet_multipliers(p, xf[None], np.array([2 * np.pi * f / 3]))).max() < 1, f
        assert 20 * np.log10(orbit_measures.gain_rms(p, xf[None])[0]) == pytest.approx(gain, abs=5e-3), f
    ranges = read_columns(reference / "results" / "subharmonic_ranges.csv")
    row = np.flatnonzero((ranges["amplitude_Nm"] == amplitude) & (ranges["nu"] == 3))
    assert row.size == 1 and ranges["status"][row[0]] == "found"
    assert ranges["stable_from_Hz"][row[0]] <= f_runs.min() and f_runs.max() <= ranges["stable_to_Hz"][row[0]]


def test_shooting_is_solve_ivps_dop853_to_its_tolerance(paper):
    # pipeline.solvers.shooting runs Hairer's DOP853 (scipy.integrate.ode); the same method by solve_ivp, at the same
    # tolerances, on orbits along the +-15 N m branch: the same monodromy and end state to 1e-8
    from scipy.integrate import solve_ivp

    from pipeline.model import elastic_element
    from pipeline.solvers import balance_kernel, shooting

    J, D = paper.actuator.J_act, paper.actuator.D_act
    b = branch_continuation.branch(paper.nsee, J, D, 15.0, 2 * np.pi * 5.0, 2 * np.pi * 30.0)
    law = elastic_element.compiled_law(paper.nsee)
    for i in np.linspace(0, b.omega.size - 1, 6).astype(int):
        theta0, v0 = (
            float(c[0]) for c in orbit_measures.initial_state(b.problem, b.coefficients[i : i + 1], b.omega[i : i + 1])
        )
        M, end = shooting.monodromy(paper.nsee, J, D, 15.0, b.omega[i], theta0, v0)
        y = solve_ivp(
            lambda t, y: balance_kernel.variational_rhs(t, y, 15.0, b.omega[i], J, D, law),
            (0, 2 * np.pi / b.omega[i]),
            [theta0, v0, 1, 0, 0, 1],
            method="DOP853",
            rtol=shooting.RTOL,
            atol=shooting.ATOL,
        ).y[:, -1]
        assert np.abs(M - y[2:].reshape(2, 2)).max() <= 1e-8 * max(1.0, np.abs(M).max())
        assert np.abs(end - y[:2]).max() <= 1e-8 * max(abs(theta0), abs(v0))
