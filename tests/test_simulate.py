"""Sec. IV: the batched integrator against independent solutions.

Oracles: scipy's solve_ivp (DOP853, rtol 1e-10, atol 1e-12) one case at a
time, and, for the linear DF model, the exact solution of the linear ODE.
Tolerances from the issue: gains within 0.01 dB, traces within 1e-6 of
their peak.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from pipeline.model.describing_function import amplitude_from_torque, describing_function
from pipeline.solvers import oracles
from pipeline.solvers.simulate import case_status, simulate

SETTLE_RTOL, MAX_TIME_S = 1e-6, 10.0
# (amplitude_Nm, freq_Hz): the paper's four trace cases and a spread of the sweep
CASES = [(15, 2), (1, 2), (15, 12), (1, 12), (9, 17.3), (5, 33.0), (13, 7.5), (3, 1.0), (15, 30.0)]


def db(x):
    return 20 * np.log10(x)


@pytest.fixture(scope="module")
def physical(paper):
    A = np.array([a for a, _ in CASES], dtype=float)
    omega = 2 * np.pi * np.array([f for _, f in CASES])
    result = simulate(
        paper.nsee, paper.actuator, A, omega, None, SETTLE_RTOL, MAX_TIME_S, physical=True, samples_per_period=50
    )
    return A, omega, result


def test_physical_gains_match_solve_ivp(paper, physical):
    A, omega, res = physical
    assert res.settled.all()
    for i in range(A.size):
        ref = oracles.solve_case(paper.nsee, paper.actuator, A[i], omega[i], None, res.periods[i])
        window, steady = oracles.gains(ref["boundary"], A[i], omega[i], res.steady_periods[i])
        assert db(res.gain_window[i]) == pytest.approx(db(window), abs=0.01)
        assert db(res.gain_steady[i]) == pytest.approx(db(steady), abs=0.01)


def test_physical_traces_match_solve_ivp(paper, physical):
    A, omega, res = physical
    for i in range(A.size):
        ref = oracles.solve_case(
            paper.nsee, paper.actuator, A[i], omega[i], None, res.periods[i], samples_per_period=50
        )
        ours, theirs = res.traces[i], ref["trace"]
        assert ours["t_s"] == pytest.approx(theirs["t_s"], rel=1e-12, abs=1e-12)
        for key in ("tau_act_Nm", "tau_hb_Nm", "theta_rad", "omega_rad_per_s"):
            peak = np.max(np.abs(theirs[key]))
            assert np.max(np.abs(ours[key] - theirs[key])) <= 1e-6 * peak, key


def test_settled_state_repeats_after_its_period(paper, physical):
    # The steady state is a fixed point of the P-period map, and not of a shorter one.
    A, omega, res = physical
    for i in range(A.size):
        P = res.steady_periods[i]
        ref = oracles.solve_case(paper.nsee, paper.actuator, A[i], omega[i], None, res.periods[i])
        theta = ref["boundary"][:, 0]
        scale = np.max(np.abs(res.traces[i]["theta_rad"][-50 * P :]))
        assert abs(theta[-1] - theta[-1 - P]) <= 1e-5 * scale
        if P > 1:
            assert abs(theta[-1] - theta[-2]) > 1e-3 * scale


def test_a_subharmonic_steady_state_exists(physical):
    # Table I at +-15 Nm, 30 Hz settles on a response that repeats every
    # three input periods (the 1/3 subharmonic of a cubic-like spring).
    A, omega, res = physical
    i = CASES.index((15, 30.0))
    assert res.steady_periods[i] == 3


def linear_response(J, D, N, A, omega, t):
    """Exact theta(t) of J theta'' + D theta' + N theta = A sin(omega t) from rest."""
    H = 1 / (N - J * omega**2 + 1j * D * omega)
    particular = A * np.imag(H * np.exp(1j * omega * t))
    # homogeneous part fixed by theta(0) = theta'(0) = 0
    roots = np.roots([J, D, N])
    p0, v0 = -A * np.imag(H), -A * np.real(H) * omega
    c = np.linalg.solve(np.array([[1, 1], [roots[0], roots[1]]]), np.array([p0, v0]))
    return particular + np.real(c[0] * np.exp(roots[0] * t) + c[1] * np.exp(roots[1] * t))


def test_df_model_matches_linear_theory(paper):
    nsee, act = paper.nsee, paper.actuator
    A = np.array([1.0, 15.0, 7.0, 3.0])
    f = np.array([2.0, 12.0, 21.4, 40.0])
    N = describing_function(nsee, amplitude_from_torque(nsee.law("maclaurin"), A), "maclaurin")
    res = simulate(nsee, act, A, 2 * np.pi * f, N, SETTLE_RTOL, MAX_TIME_S, physical=False)
    assert res.settled.all() and (res.steady_periods == 1).all()
    for i in range(A.size):
        omega, T = 2 * np.pi * f[i], 1 / f[i]
        steady = abs(N[i] / (N[i] - act.J_act * omega**2 + 1j * act.D_act * omega))  # |G(i omega, A)|, eq. (lpv)
        energy = quad(
            lambda t: (N[i] * linear_response(act.J_act, act.D_act, N[i], A[i], omega, t)) ** 2,
            T,
            2 * T,
            epsabs=0,
            epsrel=1e-12,
            limit=200,
        )[0]
        window = np.sqrt(2 * energy / T) / A[i]
        assert db(res.gain_steady[i]) == pytest.approx(db(steady), abs=1e-4)
        assert db(res.gain_window[i]) == pytest.approx(db(window), abs=1e-6)


def test_a_start_on_the_steady_state_is_already_settled(paper):
    # DF model (linear) started on its exact steady state: settled after the
    # fewest periods, with the gain of eq. (lpv)
    J, D, N, A = paper.actuator.J_act, paper.actuator.D_act, 40.0, 3.0
    w = 2 * np.pi * np.array([3.0, 9.0, 20.0])
    G = N / (N - J * w**2 + 1j * D * w)
    X = A * G / N  # theta = Im(X e^{iwt}) for the input A sin(wt)
    theta0, v0 = X.imag, (1j * w * X).imag
    res = simulate(
        paper.nsee,
        paper.actuator,
        np.full(3, A),
        w,
        np.full(3, N),
        1e-6,
        5.0,
        physical=False,
        initial_state=(theta0, v0),
    )
    assert res.settled.all()
    assert np.all(res.periods == 3)
    np.testing.assert_allclose(res.gain_steady, np.abs(G), rtol=1e-6)


@pytest.mark.parametrize("settle_on", ["state", "gain"])
def test_next_run_equals_a_fresh_start(paper, settle_on):
    # restarting a case at a new frequency inside one batch gives what a new
    # simulation from the same state gives, bit for bit
    A, f1, f2 = np.array([5.0, 15.0]), np.array([12.0, 18.0]), np.array([13.0, 19.0])
    first = simulate(paper.nsee, paper.actuator, A, 2 * np.pi * f1, None, 1e-6, 5.0, physical=True, settle_on=settle_on)
    fresh = simulate(
        paper.nsee,
        paper.actuator,
        A,
        2 * np.pi * f2,
        None,
        1e-6,
        5.0,
        physical=True,
        initial_state=(first.theta_end, first.v_end),
        settle_on=settle_on,
    )
    seen = []

    def next_run(i, outcome):
        seen.append(i)
        if seen.count(i) > 1:
            return None
        return 2 * np.pi * f2[i], 5.0, outcome["theta"], outcome["v"], True

    chained = simulate(
        paper.nsee,
        paper.actuator,
        A,
        2 * np.pi * f1,
        None,
        1e-6,
        5.0,
        physical=True,
        next_run=next_run,
        settle_on=settle_on,
    )
    np.testing.assert_array_equal(chained.gain_steady, fresh.gain_steady)
    np.testing.assert_array_equal(chained.theta_end, fresh.theta_end)
    np.testing.assert_array_equal(chained.periods, fresh.periods)


def test_an_offset_small_orbit_is_drifting_not_settled(paper):
    # +-1 N m at 40 Hz, started 0.013 rad off centre: the energy of tau_hb repeats to 1e-4 of the
    # input's within three periods while the mean deflection creeps back (no stiffness at theta = 0).
    # The gain test alone called it settled; with the mean it is drifting, and the state test, at its
    # time limit, says the same. Started on centre, the orbit settles.
    from pipeline.solvers import branch_continuation, orbit_measures

    w = np.full(2, 2 * np.pi * 40.0)
    b = branch_continuation.branch(paper.nsee, paper.actuator.J_act, paper.actuator.D_act, 1.0, 2 * np.pi * 39.0, w[0])
    theta0, v0 = orbit_measures.initial_state(b.problem, b.coefficients[-1:], b.omega[-1:])  # on the symmetric orbit
    start = (np.array([0.013, theta0[0]]), np.array([0.0, v0[0]]))
    gain = simulate(
        paper.nsee, paper.actuator, np.ones(2), w, None, 1e-4, 5.0, physical=True, initial_state=start, settle_on="gain"
    )
    assert list(gain.drifting) == [True, False] and list(gain.settled) == [False, True]
    assert gain.periods[0] < 20  # stopped as soon as its gain repeated, not at 5 s (200 periods)
    state = simulate(
        paper.nsee,
        paper.actuator,
        np.ones(1),
        w[:1],
        None,
        1e-6,
        0.5,
        physical=True,
        initial_state=(start[0][:1], start[1][:1]),
    )
    assert state.drifting[0] and not state.settled[0]
    assert list(
        case_status(gain.settled, gain.steady_periods, gain.deflection_max, paper.nsee.peak_deflection, gain.drifting)
    ) == ["drifting", "settled"]


def test_a_df_case_needs_a_finite_stiffness(paper):
    # the model of each case is said, not encoded: a DF case without its N is refused, not run as the physical model
    with pytest.raises(ValueError, match="finite stiffness"):
        simulate(
            paper.nsee,
            paper.actuator,
            np.ones(2),
            np.full(2, 10.0),
            np.array([30.0, np.nan]),
            1e-6,
            1.0,
            physical=False,
        )
    both = simulate(
        paper.nsee,
        paper.actuator,
        np.ones(2),
        np.full(2, 10.0),
        np.array([np.nan, 30.0]),
        1e-6,
        1.0,
        physical=[True, False],
    )
    assert np.isfinite(both.gain_window).all()


def test_the_df_closed_form_agrees_with_the_integrated_df_model(paper):
    # pipeline.solvers.linear_response (the closed form, used for DF cases without
    # traces) against pipeline.solvers.simulation_kernel's RK4 of the same linear model (used
    # when traces are recorded): under-, critically and overdamped, from
    # rest and from a state off the steady state
    J, D = paper.actuator.J_act, paper.actuator.D_act
    critical = D**2 / (4 * J)
    N = np.array([40.0, 400.0, critical, 0.3 * critical, 3.0, 40.0])
    f = np.array([2.0, 33.0, 1.0, 4.0, 0.5, 12.0])
    A = np.array([1.0, 15.0, 2.0, 5.0, 3.0, 7.0])
    start = (np.array([0.0, 0.0, 0.0, 0.01, -0.2, 0.05]), np.array([0.0, 0.0, 0.0, 0.0, 1.0, -3.0]))
    args = (paper.nsee, paper.actuator, A, 2 * np.pi * f, N, SETTLE_RTOL, MAX_TIME_S)
    closed = simulate(*args, physical=False, initial_state=start)
    integrated = simulate(*args, physical=False, initial_state=start, samples_per_period=1)  # traces: RK4
    assert closed.traces is None and integrated.traces is not None
    np.testing.assert_array_equal(closed.settled, integrated.settled)
    np.testing.assert_array_equal(closed.steady_periods, integrated.steady_periods)
    assert np.all(np.abs(closed.periods - integrated.periods) <= 1)
    np.testing.assert_allclose(db(closed.gain_window), db(integrated.gain_window), atol=1e-5)
    np.testing.assert_allclose(db(closed.gain_steady), db(integrated.gain_steady), atol=1e-5)
    # the closed form's largest deflection is the exact steady amplitude; RK4 samples it at its steps
    np.testing.assert_allclose(closed.deflection_max, integrated.deflection_max, rtol=1e-3)
    assert np.all(closed.deflection_max >= integrated.deflection_max * (1 - 1e-6))
    np.testing.assert_allclose(
        closed.theta_end, integrated.theta_end, rtol=1e-5, atol=1e-9 * np.abs(closed.theta_end).max()
    )


def test_the_compiled_loop_takes_numpys_rk4_steps_bit_for_bit(paper):
    # pipeline.solvers.simulation_kernel against pipeline.solvers.rk4 (numpy's batched RK4, through
    # oracles.rk4_fixed_steps): a never-met tolerance runs each case to its
    # time limit, PERIODS periods; the end states are the same floats
    periods = 6
    A = np.array([1.0, 7.0, 15.0])
    omega = 2 * np.pi * np.array([3.0, 12.5, 31.0])
    res = simulate(paper.nsee, paper.actuator, A, omega, None, 0.0, (periods - 0.5) * 2 * np.pi / omega, physical=True)
    assert np.all(res.periods == periods)
    theta, v = oracles.rk4_fixed_steps(paper.nsee, paper.actuator, A, omega, res.steps_per_period, periods)
    np.testing.assert_array_equal(res.theta_end, theta)
    np.testing.assert_array_equal(res.v_end, v)


# Shooting (simulate's shoot): runs the waiting rule left drifting at 1 N m, 30 Hz, or unsettled at 5 s
# (3 N m, 5 Hz on an asymmetric orbit; 5 N m, 7.3 Hz beside a symmetry-breaking point, multiplier near 1),
# and an ordinary one.
SHOT = [(1.0, 30.0), (3.0, 5.0), (5.0, 7.3), (9.0, 12.0)]


@pytest.fixture(scope="module")
def shot(paper):
    A = np.array([a for a, _ in SHOT])
    omega = 2 * np.pi * np.array([f for _, f in SHOT])
    return A, omega, simulate(paper.nsee, paper.actuator, A, omega, None, 1e-6, 5.0, physical=True, shoot=True)


def test_a_shot_steady_state_is_a_periodic_orbit_of_the_exact_model(paper, shot):
    # solve_ivp (DOP853, rtol 1e-10) started on the fixed point returns to it after one period, to the
    # integrator's accuracy, with the shot gain
    A, omega, res = shot
    assert res.settled.all() and (res.steady_periods == 1).all() and (res.shooting_periods > 0).all()
    assert not res.drifting.any()
    for i in range(A.size):
        sol = oracles.solve_case(
            paper.nsee,
            paper.actuator,
            A[i],
            omega[i],
            None,
            1,
            initial_state=(res.theta_end[i], res.v_end[i]),
            samples_per_period=400,
        )
        theta, v, q = sol["boundary"][-1]
        trace = sol["trace"]
        assert abs(theta - res.theta_end[i]) <= 1e-5 * np.max(np.abs(trace["theta_rad"]))
        assert abs(v - res.v_end[i]) <= 1e-5 * np.max(np.abs(trace["omega_rad_per_s"]))
        gain = np.sqrt(2 * q * omega[i] / (2 * np.pi)) / A[i]
        assert db(res.gain_steady[i]) == pytest.approx(db(gain), abs=1e-4)
        assert res.deflection_max[i] == pytest.approx(np.max(np.abs(trace["theta_rad"])), rel=1e-3)


def test_a_shot_steady_state_is_where_the_run_goes(paper, shot):
    # waited for long enough (60 s), each run settles where the shooting put it, with the same gain
    A, omega, res = shot
    late = simulate(paper.nsee, paper.actuator, A, omega, None, 1e-6, 60.0, physical=True)
    assert late.settled.all()
    np.testing.assert_allclose(db(late.gain_steady), db(res.gain_steady), atol=1e-4)
    assert np.all(late.periods > res.periods + res.shooting_periods)
    np.testing.assert_allclose(late.theta_end, res.theta_end, atol=1e-4 * np.max(late.deflection_max))


def test_a_run_cycling_on_a_subharmonic_is_not_shot_onto_a_period_one_orbit(paper):
    # +-15 N m at 30 Hz: from rest the run settles on a 1/3 subharmonic, while a stable period-1 orbit
    # coexists (started on the harmonic balance's orbit, the run stays on it): shooting must not put the
    # run on an attractor it is not going to
    from pipeline.solvers import branch_continuation, orbit_measures

    w = np.full(1, 2 * np.pi * 30.0)
    b = branch_continuation.branch(paper.nsee, paper.actuator.J_act, paper.actuator.D_act, 15.0, 2 * np.pi * 29.0, w[0])
    theta0, v0 = orbit_measures.initial_state(b.problem, b.coefficients[-1:], b.omega[-1:])
    on_orbit = simulate(
        paper.nsee,
        paper.actuator,
        np.full(1, 15.0),
        w,
        None,
        1e-6,
        5.0,
        physical=True,
        initial_state=(theta0, v0),
        shoot=True,
    )
    assert on_orbit.settled[0] and on_orbit.steady_periods[0] == 1
    from_rest = simulate(paper.nsee, paper.actuator, np.full(1, 15.0), w, None, 1e-6, 5.0, physical=True, shoot=True)
    assert from_rest.steady_periods[0] == 3


def test_a_shot_run_records_its_own_trace_up_to_the_shot(paper, shot):
    # with traces, shooting leaves the run's own trajectory as it was, bit for bit, and ends it where
    # the steady state was solved; the waiting run goes on from there
    A, omega, _ = shot
    shot_run = simulate(
        paper.nsee, paper.actuator, A, omega, None, 1e-6, 5.0, physical=True, samples_per_period=20, shoot=True
    )
    waited = simulate(paper.nsee, paper.actuator, A, omega, None, 1e-6, 5.0, physical=True, samples_per_period=20)
    assert shot_run.settled.all() and np.all(shot_run.periods < waited.periods)
    for i in range(A.size):
        mine, theirs = shot_run.traces[i], waited.traces[i]
        n = mine["t_s"].size
        assert n == 20 * shot_run.periods[i] + 1
        for key in mine:
            np.testing.assert_array_equal(mine[key], theirs[key][:n])


def _history(states):
    """kernel._run_case's period-end history (newest first) of states given oldest first."""
    states = np.array(states, dtype=float)[::-1]
    return np.ascontiguousarray(states[:, 0]), np.ascontiguousarray(states[:, 1])


def test_the_approach_test_reads_the_multipliers_coordinates():
    # kernel._approaches on histories x_k - x* = M^k x_0 and on ones that do not close in on x* = (1, 2)
    from pipeline.solvers.simulation_kernel import MAX_SUBHARMONIC, _approaches

    def run(M, x0, n=MAX_SUBHARMONIC + 1):
        xs = [np.asarray(x0, dtype=float)]
        for _ in range(n - 1):
            xs.append(M @ xs[-1])
        return [x + [1.0, 2.0] for x in xs]

    def approaches(states, M):
        return _approaches(*_history(states), 1.0, 2.0, M[0, 0], M[0, 1], M[1, 0], M[1, 1], 1.0, 1.0)

    c, s = np.cos(2.0), np.sin(2.0)
    spiral = 0.95 * np.array([[c, -s], [s, c]])
    shear = np.array([[0.9, 5.0], [0.0, 0.8]])  # non-normal: the plain distance grows for a while
    assert approaches(run(spiral, [0.3, 0.0]), spiral)
    xs = run(shear, [0.0, 0.1])
    assert np.abs(xs[1] - [1, 2]).max() > np.abs(xs[0] - [1, 2]).max() and approaches(xs, shear)
    assert approaches(run(np.diag([0.99, 0.2]), [0.2, 0.1]), np.diag([0.99, 0.2]))
    third = np.array([[np.cos(2 * np.pi / 3), -np.sin(2 * np.pi / 3)], [np.sin(2 * np.pi / 3), np.cos(2 * np.pi / 3)]])
    assert not approaches(run(third, [0.3, 0.0]), spiral)  # a 3-cycle around x*, whatever x*'s multipliers
    assert not approaches(run(spiral / 0.9, [0.01, 0.0]), spiral)  # moving away
    assert not approaches(run(spiral, [0.3, 0.0])[::-1], spiral)
