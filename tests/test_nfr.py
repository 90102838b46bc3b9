"""Beyond the paper: the steady-state frequency response (issue 7).

The first-harmonic DF balance, the multi-harmonic balance of the exact
model with its Floquet stability, and the stepped sweeps, each checked
against an independent computation: the linear SEA, a finite-difference
slow flow, long time-domain simulations, and each other.
"""

from dataclasses import replace

import numpy as np
import pytest
from conftest import survey_params

from pipeline.build.stage import read_columns, read_csv
from pipeline.model import describing_function
from pipeline.model.elastic_element import TorqueLaw
from pipeline.model.linear_sea_relations import transfer_function
from pipeline.solvers import branch_continuation, floquet, harmonic_balance, orbit_measures, shooting
from pipeline.solvers import first_harmonic as fh
from pipeline.solvers.simulate import simulate


@pytest.fixture(scope="module")
def jd(paper):
    return paper.actuator.J_act, paper.actuator.D_act


@pytest.fixture(scope="module")
def hb15(paper, jd):
    # the multi-harmonic branch at +-15 N m over 1..30 Hz, with its Floquet multipliers
    b = branch_continuation.branch(paper.nsee, *jd, 15.0, 2 * np.pi * 1.0, 2 * np.pi * 30.0)
    return b, floquet.floquet_multipliers(b.problem, b.coefficients, b.omega)


# -- first-harmonic balance --------------------------------------------------


@pytest.mark.parametrize("law", ["maclaurin", "exact"])
@pytest.mark.parametrize("amplitude", [1.0, 15.0])
def test_df_branch_solves_the_balance(paper, jd, law, amplitude):
    # A |N(A) - J w^2 + i D w| = A_tau at every point, to rounding
    curve, folds, limits = fh.response_curve(describing_function.df_law(paper.nsee, law), *jd, amplitude)
    assert np.max(np.abs(curve["residual"])) < 1e-13
    assert [f.kind for f in folds] == ["jump_down", "jump_up"]
    assert limits == [] and np.all(curve["piece"] == 0)


@pytest.mark.parametrize("law", ["maclaurin", "exact"])
def test_df_folds_are_where_omega_turns(paper, jd, law):
    # d omega / d A = 0 at a fold: central differences along the curve, in phase
    L = describing_function.df_law(paper.nsee, law)
    _, folds, _ = fh.response_curve(L, *jd, 15.0)
    for f in folds:
        phi = np.array([f.phi - 1e-5, f.phi + 1e-5])
        A = fh.amplitude_at_phase(L, *jd, 15.0, phi)
        w = fh.frequency(*jd, 15.0, A, phi)
        assert abs((w[1] - w[0]) / (A[1] - A[0])) * f.A / f.omega < 1e-6, f
        # and omega is extremal there: a maximum at jump-down, a minimum at jump-up
        side = fh.frequency(
            *jd,
            15.0,
            fh.amplitude_at_phase(L, *jd, 15.0, np.array([f.phi - 1e-2, f.phi + 1e-2])),
            np.array([f.phi - 1e-2, f.phi + 1e-2]),
        )
        assert np.all(side < f.omega) if f.kind == "jump_down" else np.all(side > f.omega)


def test_df_balance_of_a_linear_spring_is_the_sea_transfer_function(jd):
    # the linear limit: N(A) = k gives |G(i w)| of eq. (seatf), one branch, all stable
    k = 40.0
    curve, folds, _ = fh.response_curve(describing_function.linear_law(k), *jd, 3.0)
    expected = np.abs(transfer_function(1j * curve["omega"], *jd, k))
    np.testing.assert_allclose(curve["gain"], expected, rtol=1e-12)
    assert folds == [] and curve["stable"].all()


def test_weak_hardening_tends_to_the_linear_sea(jd):
    # N(A) = k + (3/4) eps A^2 (a Duffing spring): the gain error vanishes like eps
    k, errors = 40.0, []
    for eps in (1e-2, 1e-3, 1e-4):
        law = describing_function.DFLaw(
            "duffing", lambda A, e=eps: k + 0.75 * e * A**2, lambda A, e=eps: k + 2.25 * e * A**2, np.inf
        )
        curve, _, _ = fh.response_curve(law, *jd, 3.0)
        errors.append(np.max(np.abs(curve["gain"] / np.abs(transfer_function(1j * curve["omega"], *jd, k)) - 1)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] / errors[2] == pytest.approx(10, rel=0.05)


def test_slow_flow_stability_matches_a_finite_difference_jacobian(paper, jd):
    # stability of the DF balance: the closed-form determinant against the
    # Jacobian of the averaged equations built by quadrature of the exact law
    J, D = jd
    L = describing_function.df_law(paper.nsee, "exact")
    curve, _, _ = fh.response_curve(L, J, D, 15.0)
    p = np.linspace(0, 2 * np.pi, 4096, endpoint=False)

    def slow_flow(u, v, w):
        # theta = u cos(wt) + v sin(wt) with u' cos + v' sin = 0, averaged over a period:
        # u' = -(A_tau - s + J w^2 v + D w u) / (2 J w), v' = (-c + J w^2 u - D w v) / (2 J w)
        theta = u * np.cos(p) + v * np.sin(p)
        tau = paper.nsee.torque(theta)
        c, s = 2 * np.mean(tau * np.cos(p)), 2 * np.mean(tau * np.sin(p))
        return np.array([-(15.0 - s + J * w**2 * v + D * w * u), -c + J * w**2 * u - D * w * v]) / (2 * J * w)

    rng = np.random.default_rng(7)
    for i in rng.choice(curve["phi"].size, 40, replace=False):
        A, w, phi = curve["A"][i], curve["omega"][i], curve["phi"][i]
        u, v = -A * np.sin(phi), A * np.cos(phi)  # A sin(w t - phi)
        assert np.allclose(slow_flow(u, v, w), 0, atol=1e-10 * 15.0 / (J * w))  # an equilibrium
        h = 1e-6 * A
        jac = np.column_stack(
            [
                (slow_flow(u + h, v, w) - slow_flow(u - h, v, w)) / (2 * h),
                (slow_flow(u, v + h, w) - slow_flow(u, v - h, w)) / (2 * h),
            ]
        )
        stable = np.max(np.linalg.eigvals(jac).real) < 0
        det = fh.stability_determinant(L, J, D, np.array([A]), np.array([w]))[0]
        if abs(det) > 1e-6 * (J * w**2) ** 2:
            assert stable == (det > 0), (w / 2 / np.pi, A)


# -- multi-harmonic balance --------------------------------------------------


def test_harmonic_balance_residuals_and_truncation(hb15):
    b, _ = hb15
    for x, w, H in zip(b.coefficients, b.omega, b.harmonics):
        p = replace(b.problem, harmonics=int(H))
        R = harmonic_balance.residual(p, x[: 2 * H], w)[0]
        assert np.linalg.norm(R) <= 10 * branch_continuation.NEWTON_TOL * b.problem.A_tau
    assert b.omitted.max() <= harmonic_balance.HB_RTOL


def test_harmonic_count_falls_wherever_it_can(hb15):
    # adapt does not try H - 1 where the harmonic that falling would leave omitted is
    # above DROP_MARGIN * HB_RTOL / 100; at each such stored orbit, the orbit at H - 1
    # (Newton at the same frequency) indeed leaves more than HB_RTOL / 100 omitted
    b, _ = hb15
    lim = harmonic_balance.HB_RTOL / 100
    skipped = []
    for x, w, H in zip(b.coefficients, b.omega, b.harmonics):
        p = replace(b.problem, harmonics=int(H))
        om, top = (v[0] for v in harmonic_balance.torque_harmonics(p, x[None, : 2 * H]))
        if H > harmonic_balance.MIN_HARMONICS and om < lim and top > branch_continuation.DROP_MARGIN * lim:
            skipped.append((x, w, int(H)))
    assert len(skipped) >= 20
    for x, w, H in skipped[:: max(1, len(skipped) // 25)]:
        lower = replace(b.problem, harmonics=H - 1)
        x_lower = harmonic_balance.solve_fixed_frequency(lower, x[: 2 * (H - 1)], w)
        assert harmonic_balance.omitted_harmonic(lower, x_lower) > lim, (w / 2 / np.pi, H)


@pytest.mark.parametrize("harmonics", [3, 11, 40, harmonic_balance.FFT_HARMONICS, 90])
def test_compiled_aft_is_numpys(paper, jd, harmonics):
    # pipeline.solvers.balance_kernel.aft_residual (direct sums over the even orders;
    # from FFT_HARMONICS up, the same sums by FFT into balance_kernel.assemble)
    # against the numpy AFT (matrix products and one FFT), any coefficients
    rng = np.random.default_rng(harmonics)
    p = harmonic_balance.Problem(paper.nsee, *jd, 15.0, harmonics, 0.3, 2 * np.pi * 40)
    x = rng.normal(size=2 * harmonics) * 0.4 / np.arange(1, 2 * harmonics + 1)
    # the input at the first harmonic, or at the third (a 1:3 orbit); over every order (the mean and even ones), the input at the first or the second (a 1:2 orbit)
    for problem in (
        p,
        replace(p, forcing_order=3),
        replace(p, symmetric=False),
        replace(p, symmetric=False, forcing_order=2),
    ):
        for omega in (2 * np.pi * 3.0, 2 * np.pi * 25.0):
            for fast, slow in zip(
                harmonic_balance.residual(problem, x, omega), harmonic_balance.residual_numpy(problem, x, omega)
            ):
                np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-13 * np.abs(slow).max())
    # the Galerkin projection itself: (2/N) E^T diag(k) E by the matrix product
    E = p.basis(p.samples)
    k = paper.nsee.stiffness(E @ x)
    dense = 2.0 / E.shape[0] * E.T @ (k[:, None] * E)
    np.testing.assert_allclose(harmonic_balance.residual(p, x, 0.0)[1], dense, rtol=0, atol=1e-13 * np.abs(dense).max())
    full = replace(p, symmetric=False)
    E = full.basis(full.samples)
    k = paper.nsee.stiffness(E @ x)
    dense = 2.0 / E.shape[0] * E.T @ (k[:, None] * E)
    dense[1], dense[1, 1] = 0.0, 1.0  # b_0's row holds b_0 = 0
    np.testing.assert_allclose(
        harmonic_balance.residual(full, x, 0.0)[1], dense, rtol=0, atol=1e-13 * np.abs(dense).max()
    )


@pytest.mark.parametrize("variant", ["odd", "1:3", "every order", "every order 1:2"])
def test_compiled_corrector_takes_the_arclength_newtons_steps(hb15, variant):
    # Arc.correct (balance_kernel.arclength_correct) against arclength.correct on
    # Arc.jacobian, from predictors along stored orbits' tangents: the same
    # point to rounding, in as many iterations, and the Jacobian it keeps for the
    # tangent is the one jacobian(y) assembles; a predictor too far to converge
    # fails both ways
    b, _ = hb15
    changes = {
        "odd": {},
        "1:3": {"forcing_order": 3},
        "every order": {"symmetric": False},
        "every order 1:2": {"symmetric": False, "forcing_order": 2},
    }[variant]
    converged = 0
    for i in range(0, b.omega.size, max(1, b.omega.size // 12)):
        H = int(b.harmonics[i])
        p = replace(b.problem, harmonics=H, **changes)
        x = b.coefficients[i, : 2 * H]
        if changes:  # an orbit of this problem: Newton from the odd one at its frequency
            x = branch_continuation.resize(np.concatenate([x / p.x_ref, [0.0]]), H)[:-1] * p.x_ref
            try:
                x = harmonic_balance.solve_fixed_frequency(p, x, b.omega[i])
            except (RuntimeError, np.linalg.LinAlgError):
                continue
        python, compiled = branch_continuation.Arc(p), branch_continuation.Arc(p)
        y = np.concatenate([x / p.x_ref, [b.omega[i] / p.omega_ref]])
        direction = np.zeros(y.size)
        direction[-1] = 1.0
        t = python.tangent(y, direction)
        for step in (1e-3, 2e-2):
            y_py, its_py = python.correct_numpy(y + step * t, t)
            y_c, its_c = compiled.correct(y + step * t, t)
            assert (y_py is None) == (y_c is None), (variant, i, step)
            if y_py is None:
                continue
            converged += 1
            assert its_c == its_py
            np.testing.assert_allclose(y_c, y_py, rtol=0, atol=1e-12 * np.abs(y_py).max())
            kept = compiled._last[1]
            fresh = branch_continuation.Arc(p).jacobian(y_c)
            for a, c in zip(kept, fresh):
                np.testing.assert_array_equal(a, c)
    assert converged >= 8
    p = replace(b.problem, harmonics=int(b.harmonics[0]), **changes)
    y = np.concatenate([b.coefficients[0, : 2 * p.harmonics] / p.x_ref, [b.omega[0] / p.omega_ref]])
    far = np.concatenate([10 * y[:-1], y[-1:]])  # ten times the orbit, its a_1 held by the border
    t = np.zeros(y.size)
    t[0] = 1.0
    assert branch_continuation.Arc(p).correct_numpy(far, t) == (None, branch_continuation.NEWTON_MAX_ITER)
    assert branch_continuation.Arc(p).correct(far, t) == (None, branch_continuation.NEWTON_MAX_ITER)


def test_deflection_amplitude_is_the_orbits_maximum():
    # max |theta(t)| of an odd trigonometric polynomial against 2^20 samples
    # (whose own error is below (pi k / 2^20)^2 |theta''| / 2)
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 10)) / np.arange(1, 11) ** 2
    X[:2, 6:] = 0.0  # zero-padded rows: the same orbit at a smaller H
    t = 2 * np.pi * np.arange(2**20) / 2**20
    k = np.arange(1, 10, 2)
    dense = np.abs(np.cos(t[:, None] * k) @ X[:, 0::2].T + np.sin(t[:, None] * k) @ X[:, 1::2].T).max(axis=0)
    p = harmonic_balance.Problem(None, 1.0, 1.0, 1.0, 5, 1.0, 1.0)
    np.testing.assert_allclose(orbit_measures.deflection_amplitude(p, X), dense, rtol=1e-9)
    assert np.all(orbit_measures.deflection_amplitude(p, X) >= dense)


def test_orbit_measures_against_dense_samples(paper):
    # gain, peak and mean stiffness of rows of several own harmonic counts, in row
    # order, against 2^16 samples of each orbit by the plain sums (theta by cos and
    # sin of each order, the NSEE's numpy laws): one set of samples serves the three
    rng = np.random.default_rng(5)
    X = rng.normal(size=(7, 12)) * 0.3 / np.arange(1, 13) ** 2
    X[1, 4:] = X[4, 8:] = X[5, 2:] = 0.0  # own H 2, 4 and 1 among rows of H 6
    p = harmonic_balance.Problem(paper.nsee, 0.005, 0.1, 3.0, 6, 1.0, 1.0)
    gain, peak, k_m = orbit_measures.orbit_measures(p, X)
    t = 2 * np.pi * np.arange(2**16) / 2**16
    k = np.arange(1, 12, 2)
    theta = np.cos(t[:, None] * k) @ X[:, 0::2].T + np.sin(t[:, None] * k) @ X[:, 1::2].T
    tau = paper.nsee.torque(theta)
    np.testing.assert_allclose(gain, np.sqrt(np.mean(tau**2, axis=0)) / (3.0 / np.sqrt(2)), rtol=1e-12)
    np.testing.assert_allclose(peak, np.abs(theta).max(axis=0), rtol=1e-8)
    np.testing.assert_allclose(k_m, paper.nsee.stiffness(theta).mean(axis=0), rtol=1e-12)
    assert orbit_measures.orbit_measures(p, X, stiffness=False)[2] is None


def test_deflection_limit_test_is_the_peaks(paper):
    # _beyond (the continuation's torque-peak test) answers as the peak itself, also
    # where its bound, the sum of the amplitudes, is the peak (one harmonic) at the limit
    rng = np.random.default_rng(6)
    p = harmonic_balance.Problem(paper.nsee, 0.005, 0.1, 3.0, 5, 1.0, 1.0)
    arc = branch_continuation.Arc(p)
    for _ in range(200):
        y = np.r_[rng.normal(size=10) * 0.2 / np.arange(1, 11), 1.0]
        peak = branch_continuation.arc_deflection(arc, y)
        for limit in (
            0.5 * peak,
            peak * (1 - 1e-13),
            peak,
            peak * (1 + 1e-13),
            2 * peak,
            np.sum(np.hypot(y[:-1:2], y[1:-1:2])),
        ):
            assert branch_continuation.beyond_limit(arc, y, limit) == (peak > limit)
    single = np.r_[0.3, 0.4, np.zeros(8), 1.0]  # amplitude 0.5 exactly
    for limit in (0.5 - 1e-12, 0.5, 0.5 + 1e-12):
        assert branch_continuation.beyond_limit(arc, single, limit) == (
            branch_continuation.arc_deflection(arc, single) > limit
        )


def test_harmonic_balance_folds_are_where_omega_turns(hb15):
    # a fold: the tangent has no omega component (d omega / d A_1 = 0), the
    # balance's Jacobian in the coefficients is singular (a saddle-node), and
    # omega is extreme against the stored neighbours
    b, _ = hb15
    kinds = [f["kind"] for f in b.folds]
    assert kinds.count("jump_down") == kinds.count("jump_up") >= 1
    for f in b.folds:
        assert abs(f["tangent_omega"]) < 1e-10
        p = replace(b.problem, harmonics=f["harmonics"])
        R, R_x, _ = harmonic_balance.residual(p, f["coefficients"][: 2 * f["harmonics"]], f["omega"])
        assert np.linalg.norm(R) <= 10 * branch_continuation.NEWTON_TOL * p.A_tau
        sv = np.linalg.svd(R_x, compute_uv=False)
        assert sv[-1] / sv[0] < 1e-8, f["omega"]
        w = b.omega[f["index"] : f["index"] + 2]
        assert f["omega"] >= w.max() if f["kind"] == "jump_down" else f["omega"] <= w.min()


def test_harmonic_balance_of_a_linear_spring_is_exact(jd):
    # a linear "NSEE": no harmonics beyond the first, gain |G(i w)|, Floquet = exp(eig T)
    k = 40.0

    class Linear:
        peak_deflection = 1.0
        max_stiffness = k

        def torque(self, theta):
            return k * theta

        def stiffness(self, theta):
            return np.full(np.shape(theta), k)

        def law(self, name):
            return TorqueLaw(name, self.torque, self.stiffness, 1e3)

    J, D = jd
    b = branch_continuation.branch(Linear(), J, D, 2.0, 2 * np.pi * 1.0, 2 * np.pi * 20.0)
    assert b.folds == [] and b.harmonics.max() == harmonic_balance.MIN_HARMONICS
    np.testing.assert_allclose(
        orbit_measures.gain_rms(b.problem, b.coefficients), np.abs(transfer_function(1j * b.omega, J, D, k)), rtol=1e-10
    )
    mu = floquet.floquet_multipliers(b.problem, b.coefficients, b.omega)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-k / J, -D / J]]))
    for m, w in zip(mu[::25], b.omega[::25]):
        np.testing.assert_allclose(np.sort_complex(m), np.sort_complex(np.exp(lam * 2 * np.pi / w)), atol=1e-6)


def test_floquet_multipliers_obey_liouville(hb15, jd):
    b, mu = hb15
    J, D = jd
    np.testing.assert_allclose(np.prod(mu, axis=1).real, np.exp(-D / J * 2 * np.pi / b.omega), rtol=1e-5)


def test_floquet_multipliers_match_shooting_with_solve_ivp(paper, hb15, jd):
    # the monodromy by another route: the exact model and its variational
    # equations, integrated by solve_ivp (DOP853, rtol 1e-11) over one period
    # from the orbit's initial state, not RK4 on Hill's equation along the
    # harmonic-balance orbit; at points on every part of the branch, well clear of |mu| = 1
    b, mu = hb15
    J, D = jd
    size = np.abs(mu).max(axis=1)
    clear = np.flatnonzero(np.abs(size - 1) > 0.05)
    picks = clear[np.linspace(0, clear.size - 1, 12).round().astype(int)]
    th0, v0 = orbit_measures.initial_state(b.problem, b.coefficients[picks], b.omega[picks])
    stable = []
    for j, i in enumerate(picks):
        M, end = shooting.monodromy(paper.nsee, J, D, 15.0, b.omega[i], th0[j], v0[j])
        assert end[0] == pytest.approx(th0[j], abs=1e-6 * max(1.0, abs(th0[j])))  # the orbit closes: it is periodic
        shot = np.linalg.eigvals(M)
        np.testing.assert_allclose(np.sort(np.abs(shot)), np.sort(np.abs(mu[i])), rtol=2e-3, atol=2e-4)
        stable.append(bool(np.abs(shot).max() < 1))
    assert stable == [bool(x < 1) for x in size[picks]]
    assert True in stable and False in stable  # both kinds were checked


def _pick(b, mu, f_hz, stable, lower=None):
    """Index of the branch point nearest f_hz with the given stability (and branch)."""
    ok = (np.abs(mu).max(axis=1) < 1) == stable
    gain = orbit_measures.gain_rms(b.problem, b.coefficients)
    if lower is not None:
        ok &= (gain < 1) if lower else (gain > 1)
    cand = np.flatnonzero(ok)
    return int(cand[np.argmin(np.abs(b.omega[cand] / (2 * np.pi) - f_hz))])


def test_stable_orbits_match_long_simulations(paper, hb15):
    # a few frequencies on each stable branch: the time simulation started on
    # the orbit (plus a nudge) stays on it; steady amplitude within 0.5 %
    b, mu = hb15
    picks = [
        _pick(b, mu, 4.0, True),
        _pick(b, mu, 12.0, True),
        _pick(b, mu, 22.0, True, lower=False),
        _pick(b, mu, 22.0, True, lower=True),
        _pick(b, mu, 28.0, True),
    ]
    X, w = b.coefficients[picks], b.omega[picks]
    th0, v0 = orbit_measures.initial_state(b.problem, X, w)
    res = simulate(
        paper.nsee,
        paper.actuator,
        np.full(len(picks), 15.0),
        w,
        None,
        1e-9,
        30.0,
        physical=True,
        samples_per_period=200,
        initial_state=(th0 * 1.001, v0),
    )
    amp_hb = orbit_measures.deflection_amplitude(b.problem, X)
    for j, trace in enumerate(res.traces):
        last = np.abs(trace["theta_rad"][-201:-1]).max()
        assert last == pytest.approx(amp_hb[j], rel=5e-3)
        assert res.gain_steady[j] == pytest.approx(orbit_measures.gain_rms(b.problem, X[j : j + 1])[0], rel=5e-3)


def test_unstable_orbits_are_left_by_the_simulation(paper, hb15):
    # Floquet says unstable: the middle branch in the hysteresis band, and the
    # symmetric orbit of the symmetry-breaking window below the resonance
    b, mu = hb15
    middle = _pick(b, mu, 22.0, False)
    broken = int(np.flatnonzero((np.abs(mu).max(axis=1) > 1.5) & (b.omega < 2 * np.pi * 12))[0])
    picks = [middle, broken]
    X, w = b.coefficients[picks], b.omega[picks]
    th0, v0 = orbit_measures.initial_state(b.problem, X, w)
    res = simulate(
        paper.nsee,
        paper.actuator,
        np.full(2, 15.0),
        w,
        None,
        1e-9,
        30.0,
        physical=True,
        samples_per_period=200,
        initial_state=(th0 * (1 + 1e-4), v0),
    )
    gains = orbit_measures.gain_rms(b.problem, X)
    # off the middle branch, onto the resonant or the non-resonant one
    assert abs(20 * np.log10(res.gain_steady[0] / gains[0])) > 1.0
    # the symmetric orbit gives way to one with a mean offset
    theta = res.traces[1]["theta_rad"][-201:-1]
    assert abs(theta.mean()) > 1e-2 * np.abs(theta).max()


def test_the_branch_under_a_fold_above_the_range_is_traced(tmp_path):
    # survey a02 at +-16 N m: the resonant branch climbs past the top of the range (its jump-down fold
    # lies above 40 Hz), so the piece from the bottom ends at the top on it; the branch connected to
    # omega -> inf lies under it, with its jump-up fold inside the range. A run from rest at 36 Hz
    # settles on that lower branch: its gain is the branch's there
    pa = survey_params(2, tmp_path)
    b = branch_continuation.branch(
        pa.nsee, pa.actuator.J_act, pa.actuator.D_act, 16.0, 2 * np.pi * 25.0, 2 * np.pi * 40.0
    )
    assert [(e["start"], e["status"]) for e in b.ends] == [("low", "range_end"), ("high", "joined")]
    up = [f["omega"] / (2 * np.pi) for f in b.folds if f["kind"] == "jump_up"]
    assert len(up) == 1 and 25.0 < up[0] < 40.0
    run = simulate(
        pa.nsee, pa.actuator, np.array([16.0]), np.array([2 * np.pi * 36.0]), None, 1e-9, 30.0, physical=True
    )
    # the lower branch of the second piece, from the jump-up fold to the top
    lower = (b.piece == 1) & (b.tangent_omega > 0)
    at = np.flatnonzero(lower)[np.argmin(np.abs(b.omega[lower] - 2 * np.pi * 36.0))]
    x = harmonic_balance.solve_fixed_frequency(b.problem, b.coefficients[at], 2 * np.pi * 36.0)
    assert orbit_measures.gain_rms(b.problem, x[None])[0] == pytest.approx(run.gain_steady[0], rel=1e-3)


# -- stepped sweeps and the stage outputs -----------------------------------


def test_stepped_sweeps_jump_at_the_folds(reference):
    rows = read_csv(reference / "results" / "folds.csv")
    assert list(rows) == ["amplitude_Nm", "method", "jump_down_Hz", "jump_down_status", "jump_up_Hz", "jump_up_status"]
    table = {(float(a), m): (float(d), float(u)) for a, m, d, _, u, _ in zip(*rows.values())}
    # the paper's actuator has both folds of every balance, and each sweep's jump, in the range
    for a, m, d, ds, u, us in zip(*rows.values()):
        assert (
            (ds, us) == ("found", "found")
            if m in ("df_maclaurin", "df_exact", "multiharmonic")
            else "found" in (ds, us)
        ), (a, m)
    methods = {m for _, m in table}
    assert methods == {"df_maclaurin", "df_exact", "multiharmonic", "sweep_up", "sweep_down", "from_rest"}
    for a in sorted({a for a, _ in table}):
        down, up = table[a, "multiharmonic"]
        assert up < down
        assert table[a, "sweep_up"][0] == pytest.approx(down, abs=0.05)
        assert table[a, "sweep_down"][1] == pytest.approx(up, abs=0.05)
        assert table[a, "df_exact"][0] == pytest.approx(down, abs=0.1)
        assert up <= table[a, "from_rest"][0] <= down  # from rest it falls off inside the band


def test_nfr_md_gives_a_bandwidth_per_amplitude(reference, paper):
    text = (reference / "results" / "nfr.md").read_text()
    table = text.split("## The bandwidth at each amplitude", 1)[1].split("\n\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [float(r.split("|")[1]) for r in rows] == list(paper.experiment.torque_amplitudes_Nm)
    for r in rows:
        guaranteed = float(r.split("|")[5].strip().strip("*"))
        best = float(r.split("|")[6])
        assert paper.experiment.sweep_freq_min_Hz < guaranteed < best


def test_branch_file_is_consistent(reference):
    c = read_csv(reference / "results" / "nfr_branches.csv")
    method = np.array(c["method"])
    residual = np.array(c["residual"], dtype=float)
    assert np.max(residual[method != "multiharmonic"]) < 1e-12
    assert np.max(residual[method == "multiharmonic"]) < 1e-10


def test_harmonic_balance_starts_inside_rich_dynamics(paper, jd):
    # at +-6 N m, 4 Hz a pure sine in phase with the input is too far from the
    # orbit for Newton; the start from the DF balance, damped, converges
    b = branch_continuation.branch(paper.nsee, *jd, 6.0, 2 * np.pi * 4.0, 2 * np.pi * 6.0)
    assert b.omega[0] == pytest.approx(2 * np.pi * 4.0) and b.omitted.max() <= harmonic_balance.HB_RTOL


# -- the time domain against the harmonic balance (issue 13) ---------------


def test_drifting_steps_tend_to_the_harmonic_balance(reference):
    # the up-sweep that ends drifting, continued: its mean offset shrinks, its gain falls towards
    # the symmetric orbit's, at a late rate of the order of k_m / D (the orbit's mean-mode rate)
    from pipeline.solvers.bandwidth import select_rows

    d = read_columns(reference / "results" / "stepped_drift.csv")
    br = read_columns(reference / "results" / "nfr_branches.csv")
    assert d["t_s"].size, "the paper's smallest up-sweep ends drifting"
    a, f = d["amplitude_Nm"][0], d["freq_Hz"][0]
    hb = select_rows(br, method="multiharmonic", amplitude_Nm=a)
    at = int(np.argmin(np.abs(hb["freq_Hz"] - f)))
    m = np.abs(d["mean_rad"])
    assert np.all(np.diff(m) <= 1e-3 * m[:-1])  # monotone decay of the offset
    assert d["gain_dB"][-1] < d["gain_dB"][0] - 20 and d["gain_dB"][-1] > hb["gain_dB"][at]
    late = d["t_s"] >= d["t_s"][-1] / 2
    rate = -np.polyfit(d["t_s"][late], np.log(m[late]), 1)[0]
    assert 1.0 <= rate / (hb["mean_stiffness_Nm_per_rad"][at] / 0.1) <= 2.0  # D_act = 0.1 N m s/rad


def test_nfr_md_states_the_bandwidths_bandwidth_csv_holds(reference):
    # the report is rendered from the results: per amplitude, its guaranteed and best-case bandwidth and the exact
    # DF balance's pair are bandwidth.csv's values, to the digits printed
    import csv

    text = (reference / "results" / "nfr.md").read_text()
    bw = {(r["amplitude_Nm"], r["method"]): r for r in csv.DictReader((reference / "results" / "bandwidth.csv").open())}
    rows = [line.strip("|").split("|") for line in text.splitlines() if line.startswith("| ") and "**" in line]
    assert len(rows) == len({a for a, _ in bw})
    for cells in rows:
        a, guaranteed, best, df = float(cells[0]), cells[4].strip(" *"), cells[5].strip(), cells[7].strip()
        hb, exact = bw[repr(a), "multiharmonic"], bw[repr(a), "df_exact"]
        assert float(guaranteed) == pytest.approx(float(hb["guaranteed_Hz"]), abs=0.005)
        assert float(best) == pytest.approx(float(hb["best_case_Hz"]), abs=0.005)
        assert [float(x) for x in df.split(" / ")] == pytest.approx(
            [float(exact["guaranteed_Hz"]), float(exact["best_case_Hz"])], abs=0.005
        )


def test_a_fold_the_branch_passes_outside_the_range_is_where_it_lies():
    # issue 32's params survey (p09: 14-42 Hz): a multi-harmonic piece runs from one end of the range to the other,
    # but dips to a jump-up fold at 10 Hz on the way; that fold is "below_range", not a value outside the range
    from pipeline.solvers.bandwidth import balance_folds

    branch = dict(
        freq_Hz=np.array([14.0, 19.9, 10.05, 42.0]),
        gain_dB=np.array([0.0, 9.0, -1.0, -20.0]),
        fold=np.array(["", "jump_down", "jump_up", ""]),
    )
    pieces = dict(
        piece=np.array([0]),
        from_end=np.array(["range_end"]),
        to_end=np.array(["range_end"]),
        from_Hz=np.array([14.0]),
        to_Hz=np.array([42.0]),
    )
    down, up = balance_folds(branch, pieces, 14.0, 42.0)
    assert down == (19.9, "found")
    assert np.isnan(up[0]) and up[1] == "below_range"
    # inside the range it is a value
    assert balance_folds(
        dict(branch, freq_Hz=np.array([10.0, 19.9, 15.0, 42.0])), dict(pieces, from_Hz=np.array([10.0])), 10.0, 42.0
    )[1] == (15.0, "found")
