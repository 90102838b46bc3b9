"""The oracles of the integrators: scipy's solve_ivp one case at a time, and numpy's batched RK4.

Used by tests/test_simulate.py and by ``make bench``; the pipeline's results
never come from here.
"""

import numpy as np
from scipy.integrate import solve_ivp

from pipeline.solvers.rk4 import rk4_step


def solve_case(
    nsee,
    actuator,
    amplitude_Nm,
    omega,
    stiffness,
    periods,
    rtol=1e-10,
    atol=1e-12,
    samples_per_period=None,
    initial_state=(0.0, 0.0),
):
    """Integrate one case over ``periods`` input periods with DOP853.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    actuator : pipeline.model.params.Actuator
    amplitude_Nm, omega : float
        A_tau [N m] and omega [rad/s].
    stiffness : float or None
        N [N m/rad] of a DF model case; None for the physical model.
    periods : int
        Input periods to integrate, from ``initial_state``.
    rtol, atol : float
        solve_ivp tolerances.
    samples_per_period : int, optional
        Also return the trace at this many samples per period.
    initial_state : (float, float), optional
        (theta [rad], theta' [rad/s]) at t = 0; at rest by default.

    Returns
    -------
    dict
        ``boundary``: (periods + 1, 3) array of (theta, v, q) at t = k T,
        q = int tau_hb^2 dt; ``trace``: dict of t_s, tau_act_Nm, tau_hb_Nm,
        theta_rad, omega_rad_per_s (with samples_per_period).
    """
    J, D = actuator.J_act, actuator.D_act
    law = nsee.torque if stiffness is None else (lambda th: stiffness * th)
    T = 2 * np.pi / omega

    def rhs(t, y):
        tau = law(y[0])
        return [y[1], (amplitude_Nm * np.sin(omega * t) - D * y[1] - tau) / J, tau * tau]

    sol = solve_ivp(
        rhs,
        (0.0, periods * T),
        [float(initial_state[0]), float(initial_state[1]), 0.0],
        method="DOP853",
        rtol=rtol,
        atol=atol,
        dense_output=True,
    )
    out = {"boundary": sol.sol(T * np.arange(periods + 1)).T}
    if samples_per_period:
        t = T * np.arange(periods * samples_per_period + 1) / samples_per_period
        theta, v, _ = sol.sol(t)
        out["trace"] = {
            "t_s": t,
            "tau_act_Nm": amplitude_Nm * np.sin(omega * t),
            "tau_hb_Nm": law(theta),
            "theta_rad": theta,
            "omega_rad_per_s": v,
        }
    return out


def gains(boundary, amplitude_Nm, omega, steady_periods):
    """Eq. (gain) over [T, 2T] and over the last ``steady_periods`` periods.

    Parameters
    ----------
    boundary : ndarray, shape (periods + 1, 3)
        solve_case's (theta, v, q) at each period end.
    amplitude_Nm, omega : float
        A_tau [N m], omega [rad/s].
    steady_periods : int
        P of the steady state (0: not settled, read over one).

    Returns
    -------
    (float, float)
        The window's and the steady state's gain.
    """
    T = 2 * np.pi / omega
    q = boundary[:, 2]
    window = np.sqrt(2 * (q[2] - q[1]) / T) / amplitude_Nm
    P = max(int(steady_periods), 1)
    steady = np.sqrt(2 * (q[-1] - q[-1 - P]) / (P * T)) / amplitude_Nm
    return window, steady


def rk4_fixed_steps(nsee, actuator, amplitude_Nm, omega, M, periods):
    """The physical model from rest over ``periods`` periods of ``M`` RK4 steps each, by numpy's batched RK4.

    pipeline.solvers.simulation_kernel's steps, as pipeline.solvers.rk4 took them before it: the
    forcing phase restarts each period, so every period ends on a step.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    actuator : pipeline.model.params.Actuator
    amplitude_Nm, omega : ndarray, shape (n,)
        A_tau [N m] and omega [rad/s] of each case.
    M : ndarray of int, shape (n,)
        Steps per period.
    periods : int

    Returns
    -------
    (ndarray, ndarray)
        theta [rad] and theta' [rad/s] at the end.
    """
    J, D = actuator.J_act, actuator.D_act
    h, dphi = 2 * np.pi / omega / M, 2 * np.pi / M
    theta, v = np.zeros(amplitude_Nm.size), np.zeros(amplitude_Nm.size)
    for step in range(int(M.max()) * periods):
        live = step < M * periods  # cases past their last step stand still
        phase = dphi * (np.minimum(step, M * periods) % M)
        forcing = {s: amplitude_Nm * np.sin(phase + s * dphi) for s in (0.0, 0.5, 1.0)}
        (theta_n, v_n), _ = rk4_step(lambda s, th, vv: (vv, (forcing[s] - D * vv - nsee.torque(th)) / J), (theta, v), h)
        theta, v = np.where(live, theta_n, theta), np.where(live, v_n, v)
    return theta, v
