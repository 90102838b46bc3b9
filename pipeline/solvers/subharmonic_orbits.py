"""The 1:nu subharmonic orbits of the exact model, by harmonic balance, from a time-domain orbit.

Beyond the paper. Runs from rest can settle on a steady state that repeats
after nu input periods (``steady_periods`` of pipeline.solvers.simulate): for odd nu
and the odd NSEE, an orbit with half-wave symmetry over nu T, whose
harmonics are the odd multiples of Omega = omega / nu with the input at
order nu; for even nu, every multiple of Omega (the input at an even order
rules the symmetry out). pipeline.solvers.harmonic_balance balances it as is, with the
base frequency Omega and the input at that order (``Problem.forcing_order``,
and ``symmetric=False`` for even nu); its Floquet multipliers over one
period 2 pi / Omega are the orbit's. (The 1:2 families born at period
doublings are switched onto there: pipeline.solvers.branch_switching.)

``from_time_domain`` takes the settled run's last nu periods, projects them
on the balance's harmonics of Omega and solves the balance from there;
``family`` continues that orbit in omega both ways by pseudo-arclength
(multiharmonic's corrector and harmonic count), through its folds, until
it leaves the sweep range, closes on itself, stalls, or reaches
MAX_POINTS: the family's existence range is between its folds.

Shared parameters
-----------------
params : pipeline.model.params.Params
A_tau : float
    Input torque amplitude [N m].
nu : int
    The orbit repeats after nu input periods.
"""

from dataclasses import replace

import numpy as np

from pipeline.model.budget import FAMILY_POINTS
from pipeline.model.describing_function import amplitude_from_torque
from pipeline.solvers import branch_continuation, harmonic_balance
from pipeline.solvers.simulate import simulate

SAMPLES_PER_PERIOD = 64  # of the time-domain run, per input period
MAX_POINTS = FAMILY_POINTS  # continuation points per direction


def _problem(params, A_tau, nu, harmonics):
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    x_ref = float(amplitude_from_torque(nsee.law("exact"), A_tau))
    return harmonic_balance.Problem(
        nsee,
        J,
        D,
        A_tau,
        harmonics,
        x_ref,
        2 * np.pi * params.experiment.sweep_freq_max_Hz / nu,
        forcing_order=nu,
        symmetric=nu % 2 == 1,
    )


def from_time_domain(params, A_tau, freq_hz, nu):
    """The 1:nu orbit the run from rest at (A_tau, freq_hz) settles on, balanced; or None.

    Returns
    -------
    (Problem, ndarray, float) or None
        The balance (its H raised until the omitted harmonics are below
        multiharmonic.HB_RTOL), the orbit's coefficients [rad] and Omega
        [rad/s]; None where the run does not settle on a 1:nu orbit or the
        balance does not converge from it.
    """
    exp = params.experiment
    omega = 2 * np.pi * freq_hz
    run = simulate(
        params.nsee,
        params.actuator,
        np.array([A_tau]),
        np.array([omega]),
        None,
        exp.settle_rtol,
        exp.settle_max_time_s,
        physical=True,
        samples_per_period=SAMPLES_PER_PERIOD,
    )
    if run.steady_periods[0] != nu:
        return None
    trace = run.traces[0]
    n = nu * SAMPLES_PER_PERIOD
    t, theta = trace["t_s"][-n:], trace["theta_rad"][-n:]
    Omega = omega / nu
    tau = Omega * (t - (t[-1] - nu * 2 * np.pi / omega))  # the window starts at an input period's start
    H = harmonic_balance.MIN_HARMONICS if nu % 2 else 2 * harmonic_balance.MIN_HARMONICS
    while True:
        problem = _problem(params, A_tau, nu, H)
        k = problem.orders
        x = np.empty(2 * H)
        x[0::2] = np.where(k == 0, 1, 2)[:, None] / n * np.cos(np.outer(k, tau)) @ theta
        x[1::2] = 2 / n * np.sin(np.outer(k, tau)) @ theta
        try:
            x = harmonic_balance.solve_fixed_frequency(problem, x, Omega)
        except (RuntimeError, np.linalg.LinAlgError):
            return None
        if (
            harmonic_balance.omitted_harmonic(problem, x) <= harmonic_balance.HB_RTOL
            or H >= harmonic_balance.MAX_HARMONICS
        ):
            return problem, x, Omega
        H = min(2 * H, harmonic_balance.MAX_HARMONICS)


def family(problem, x, Omega, Omega_range):
    """The 1:nu family through (x, Omega), continued both ways in Omega.

    Returns
    -------
    dict
        A pipeline.solvers.orbit_families family: ``omega`` (the base frequency Omega)
        [rad/s], ``coefficients`` (n, 2 H_max) [rad], ``harmonics``,
        ``point`` ("jump_down", "jump_up" or ""), ``direction`` (+1 from the
        start up, -1 down) per point, in order along the family from its
        low end (a closed family from its lowest fold once round),
        ``problem`` (at H_max) and ``ends``: how each direction ended
        (multiharmonic.FOLLOW_ENDS keys).
    """
    cont = branch_continuation._Continuation(problem)
    y0 = np.concatenate([x / problem.x_ref, [Omega / problem.omega_ref]])
    runs, ends = [], []
    for sign in (1.0, -1.0):
        start = np.zeros(y0.size)
        start[-1] = sign
        arc = cont.arc(problem.harmonics)
        t = arc.tangent(y0, start)
        points, status = branch_continuation.follow(
            cont, (y0, t, problem.harmonics), Omega_range, MAX_POINTS, close_to=y0
        )
        runs.append((sign, points))
        ends.append(status)
        if status == "closed":
            break
    # from the low end: the downward run reversed, then the upward one past the shared start
    up = [(p, 1.0) for p in runs[0][1]]
    down = [(p, -1.0) for p in runs[1][1][::-1]] if len(runs) > 1 else []
    rows = down + (up[1:] if down else up)
    if ends == ["closed"]:
        # once round, from the fold at the lowest frequency to the point before it (the run's last point, past its start, dropped)
        loop = up[:-1]
        folds = [i for i, (p, _) in enumerate(loop) if p[3] == "jump_up"] or [0]
        i0 = min(folds, key=lambda i: loop[i][0][0][-1])
        rows = loop[i0:] + loop[:i0]
    H_max = max(p[0][2] for p in rows)
    X = np.array([branch_continuation.resize(p[0][0], H_max)[:-1] for p in rows]) * problem.x_ref
    return dict(
        omega=np.array([p[0][0][-1] for p in rows]) * problem.omega_ref,
        coefficients=X,
        harmonics=np.array([p[0][2] for p in rows], dtype=int),
        point=np.array([p[0][3] for p in rows]),
        direction=np.array([p[1] for p in rows]),
        problem=replace(problem, harmonics=H_max),
        ends=ends,
    )
