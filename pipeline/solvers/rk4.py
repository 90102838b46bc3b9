"""One classical Runge-Kutta step, for every case of a batch at once, in numpy.

The fourth-order method with its stages at the start, the middle (twice)
and the end of the step, on arrays of cases: the pipeline's integrator
before pipeline.solvers.simulation_kernel's compiled loops (the time-domain runs of Sec.
IV-A/B, the Floquet multipliers, the closed loops), which write out the
same stages for one case at a time. ``make bench`` times the kernel
against it, on the same steps, in the same process.
"""

STAGES = (0.0, 0.5, 0.5, 1.0)  # each stage's point in the step, as a fraction of it


def rk4_step(rhs, state, h):
    """One classical fourth-order Runge-Kutta step of ``state`` by ``h``.

    Parameters
    ----------
    rhs : callable
        ``rhs(s, *state)`` with ``s`` the stage's point in the step (0, 1/2
        or 1, a fraction of ``h``): the derivatives of each state variable,
        in order, then any integrands whose integrals over the step are
        wanted too (quadratures that do not feed back, so no stage values
        are formed for them).
    state : tuple of ndarray
        The state variables, each of shape (n,) or broadcastable.
    h : float or ndarray
        The step (per case); a zero step leaves a case where it is.

    Returns
    -------
    (list of ndarray, list of ndarray)
        The state after the step, and each integrand's integral over it
        (Simpson's weights, exact for the step's cubic).
    """
    # lists, not generators, and no zip(strict=): the stepped sweeps run a
    # few cases for many steps, where this overhead is what a step costs
    h2, h6 = 0.5 * h, h / 6.0
    k1 = rhs(STAGES[0], *state)
    # zip stops at the state: no stage values of the integrands
    k2 = rhs(STAGES[1], *[y + h2 * k for y, k in zip(state, k1)])
    k3 = rhs(STAGES[2], *[y + h2 * k for y, k in zip(state, k2)])
    k4 = rhs(STAGES[3], *[y + h * k for y, k in zip(state, k3)])
    weighted = [h6 * (a + 2 * b + 2 * c + d) for a, b, c, d in zip(k1, k2, k3, k4)]
    return [y + w for y, w in zip(state, weighted)], weighted[len(state) :]
