"""Floquet multipliers by shooting: the exact model's monodromy by solve_ivp.

The independent route to a periodic orbit's stability (beyond the paper):
the exact model J theta'' + D theta' + tau_ns(theta) = A_tau sin(omega t)
(eq. tns) and its variational equation J d'' + D d' + k_ns(theta) d = 0
(eq. kns) integrated together over one period from the orbit's initial
state, by DOP853 at tight tolerance (Hairer's code, scipy.integrate.ode),
rather than RK4 on Hill's equation along the harmonic-balance orbit
(pipeline.solvers.harmonic_balance). It
also says whether the orbit closes: how periodic the harmonic balance's
orbit is in the exact model.
"""

import warnings

import numpy as np
from scipy.integrate import ode, solve_ivp

from pipeline.model import elastic_element
from pipeline.solvers import balance_kernel

RTOL, ATOL = 1e-11, 1e-13
MAX_STEPS = 100_000  # per call of the Fortran DOP853; past it, solve_ivp's DOP853 takes over


def monodromy(nsee, J, D, A_tau, omega, theta0, v0, periods=1):
    """The monodromy matrix of the orbit through (theta0, v0), and the state after ``periods`` input periods.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    A_tau, omega : float
        Input amplitude [N m] and frequency [rad/s].
    theta0, v0 : float
        Initial deflection [rad] and rate [rad/s].
    periods : int
        Input periods the orbit repeats after (nu of a 1:nu subharmonic).

    Returns
    -------
    (ndarray, ndarray)
        The 2 x 2 monodromy (rows d, d'; a column per unit start) and
        (theta, theta') at t = periods 2 pi / omega.
    """

    law = elastic_element.compiled_law(nsee)
    if law is not None:  # the NSEE's law, compiled (pipeline.solvers.balance_kernel.variational_rhs)

        def rhs(t, y):
            return balance_kernel.variational_rhs(t, y, A_tau, omega, J, D, law)

    else:

        def rhs(t, y):
            theta, v, p11, p12, p21, p22 = y
            k = float(nsee.stiffness(np.array([theta]))[0])
            a = (A_tau * np.sin(omega * t) - D * v - float(nsee.torque(np.array([theta]))[0])) / J
            return [v, a, p21, p22, -(k * p11 + D * p21) / J, -(k * p12 + D * p22) / J]

    T, start = periods * 2 * np.pi / omega, [theta0, v0, 1.0, 0.0, 0.0, 1.0]
    # the method of solve_ivp's DOP853 with its step loop in Fortran (make bench: the ratio per orbit), the same to 1e-11
    solver = ode(rhs).set_integrator("dop853", rtol=RTOL, atol=ATOL, nsteps=MAX_STEPS)
    solver.set_initial_value(start, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "larger nsteps is needed": answered below
        end = solver.integrate(T)
    if not solver.successful():
        end = solve_ivp(rhs, (0.0, T), start, method="DOP853", rtol=RTOL, atol=ATOL).y[:, -1]
    return end[2:].reshape(2, 2), end[:2]
