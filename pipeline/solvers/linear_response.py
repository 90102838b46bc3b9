"""The DF model's time response in closed form: no integration at all.

At a fixed amplitude the describing-function model of eq. (df) is linear,
J theta'' + D theta' + N theta = A_tau sin(omega t), so its response from
any state is the steady state (eq. lpv) plus a free transient:

    x(t) = x_ss(t) + e^{F t} (x(0) - x_ss(0)),   F = [[0, 1], [-N/J, -D/J]],
    theta_ss(t) = Im(X e^{i omega t}),  X = A_tau / (N - J omega^2 + i D omega),

with e^{F t} = e^{mu t} [c(t) I + s(t) (F - mu I)], mu = -D/(2J),
delta^2 = mu^2 - N/J, and (c, s) = (cosh, sinh/delta)(delta t), (cos,
sin/w_d)(w_d t) with w_d^2 = -delta^2, or (1, t): one formula for the
under-, over- and critically damped cases (F - mu I squares to delta^2 I).

``from_state`` gives pipeline.solvers.simulate's per-case outcome for such cases:
the same settling test at the same period ends (the state after P = 1
period, from the exact period map; the range it is measured against, the
steady amplitude),
the time limit of the same step grid, and eq. (gain)'s energy over [T, 2T]
and over the last period by Gauss-Legendre quadrature of the closed form
(8 nodes per panel, a panel per 32 steps of pipeline.solvers.simulate's rule: the
quadrature error is far below the integrator's); the largest deflection
over the last period is the steady amplitude |X|, or the largest at those
nodes where the transient makes it larger.
"""

import numpy as np

from pipeline.solvers.simulation_kernel import MIN_PERIODS

_GAUSS_NODES = 8
_STEPS_PER_PANEL = 32  # 1.6 rad of the fastest motion per panel: Gauss-Legendre's error ~1e-10
_CHUNK_NODES = 1 << 20  # quadrature nodes evaluated at once


def _free(t, mu, delta2):
    """(e^{mu t} c(t), e^{mu t} s(t)) of e^{F t} = e^{mu t} [c I + s (F - mu I)], arrays of t's shape.

    Overdamped, as e^{(mu - delta) t} times (1 + e^{2 delta t}) / 2 and
    expm1(2 delta t) / (2 delta): no overflow, no cancellation at small delta.
    """
    root = np.sqrt(np.abs(delta2))
    over = delta2 > 0
    x = np.where(over, 0.0, root * t)  # the underdamped phase w_d t
    slow = np.exp(np.where(over, mu - root, mu) * t)
    grow = np.expm1(np.where(over, 2 * root * t, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(over, 1 + 0.5 * grow, np.cos(x))
        s = np.where(
            over,
            0.5 * grow / np.where(over, root, 1.0),
            np.where(root > 0, np.sin(x) / np.where(root > 0, root, 1.0), t),
        )
    return slow * c, slow * s


class _Cases:
    """The closed-form response of n cases, evaluated at times t of shape (n, ...)."""

    def __init__(self, J, D, N, A_tau, omega, theta0, v0):
        self.N, self.omega = N, omega
        self.X = A_tau / (N - J * omega**2 + 1j * D * omega)  # theta_ss = Im(X e^{i omega t})
        self.mu = np.full(N.shape, -D / (2 * J))
        self.delta2 = self.mu**2 - N / J
        self.k = N / J  # F = [[0, 1], [-k, 2 mu]]
        self.d0 = (theta0 - self.X.imag, v0 - (1j * omega * self.X).imag)  # x(0) - x_ss(0)

    def state(self, t, rows=slice(None)):
        """(theta, theta') at t, shape (len(rows), ...), of the cases ``rows``."""
        sh = (-1,) + (1,) * (t.ndim - 1)
        mu, k, w, X = (a[rows].reshape(sh) for a in (self.mu, self.k, self.omega, self.X))
        d_theta, d_v = (d[rows].reshape(sh) for d in self.d0)
        ec, es = _free(t, mu, self.delta2[rows].reshape(sh))
        # (F - mu I) d = (-mu d_theta + d_v, -k d_theta + mu d_v)
        theta = ec * d_theta + es * (-mu * d_theta + d_v)
        v = ec * d_v + es * (-k * d_theta + mu * d_v)
        e = np.exp(1j * w * t)
        return (X * e).imag + theta, (1j * w * X * e).imag + v


def _window(cases, start, T, panels):
    """(int (N theta)^2 dt, max |theta|) over [start, start + T] of each case, by composite Gauss-Legendre."""
    x, wts = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    energy, peak = np.empty(start.size), np.empty(start.size)
    for p in np.unique(panels):  # the cases with p panels, in chunks of at most _CHUNK_NODES nodes
        rows = np.flatnonzero(panels == p)
        for sel in np.array_split(rows, -(-rows.size * p * _GAUSS_NODES // _CHUNK_NODES)):
            width = T[sel] / p
            t = start[sel][:, None, None] + width[:, None, None] * (np.arange(p)[None, :, None] + 0.5 * (x + 1))
            theta, _ = cases.state(t, sel)
            energy[sel] = np.sum(wts * (cases.N[sel][:, None, None] * theta) ** 2, axis=(1, 2)) * 0.5 * width
            peak[sel] = np.abs(theta).max(axis=(1, 2))
    return energy, peak


def from_state(J, D, N, A_tau, omega, theta0, v0, M, t_max, settle_rtol):
    """pipeline.solvers.simulate's outcome of DF-model cases, from the closed form.

    Parameters
    ----------
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    N, A_tau, omega, theta0, v0, t_max : ndarray, shape (n,)
        DF stiffness [N m/rad], torque amplitude [N m], input frequency
        [rad/s], initial state [rad], [rad/s] at t = 0, time limit [s].
    M : ndarray of int, shape (n,)
        pipeline.solvers.simulate's steps per period: its time limit is met on that
        grid's period ends, and the quadrature follows its resolution.
    settle_rtol : float
        The settling tolerance of pipeline.solvers.simulate.

    Returns
    -------
    dict of ndarray, shape (n,)
        gain_window, gain_steady, theta_end, v_end, deflection_max (float),
        steady_periods, periods (int), as pipeline.solvers.simulation_kernel's outcome columns.
    """
    n = N.size
    cases = _Cases(J, D, N, A_tau, omega, theta0, v0)
    Tj = M * (2 * np.pi / omega / M)  # the period as the step grid sums it
    # the time limit: the first period end p >= 2 with p Tj >= t_max
    p = np.ceil(t_max / Tj).astype(int)
    p = np.where((p - 1) * Tj >= t_max, p - 1, p)
    p_limit = np.maximum(2, np.where(p * Tj < t_max, p + 1, p))
    # the settling test at every period end up to the limit, on the exact
    # period map: the transient d_k = Phi^k d_0, Phi = e^{F Tj}; the state
    # changes over one period by d_k - d_{k-1}
    ec, es = _free(Tj, cases.mu, cases.delta2)
    mu, kk = cases.mu, cases.k
    phi = ((ec - mu * es, es), (-kk * es, ec + mu * es))
    ss_theta, ss_v = cases.X.imag, (1j * omega * cases.X).imag
    amplitude = np.abs(cases.X)
    d_theta, d_v = cases.d0
    periods = np.zeros(n, dtype=int)  # 0 until the case stops
    settled = np.zeros(n, dtype=bool)
    theta_end, v_end = np.full(n, np.nan), np.full(n, np.nan)
    for k in range(1, int(p_limit.max()) + 1):
        new_theta = phi[0][0] * d_theta + phi[0][1] * d_v
        new_v = phi[1][0] * d_theta + phi[1][1] * d_v
        with np.errstate(invalid="ignore", divide="ignore"):
            change = np.maximum(np.abs(new_theta - d_theta) / amplitude, np.abs(new_v - d_v) / (omega * amplitude))
        d_theta, d_v = new_theta, new_v
        ok = (periods == 0) & (k >= MIN_PERIODS) & (change <= settle_rtol)
        stop = ok | ((periods == 0) & (k >= p_limit))
        settled |= ok
        periods[stop] = k
        theta_end[stop], v_end[stop] = ss_theta[stop] + d_theta[stop], ss_v[stop] + d_v[stop]
        if periods.all():
            break
    panels = np.maximum(1, np.ceil(M / _STEPS_PER_PANEL)).astype(int)
    window, _ = _window(cases, Tj, Tj, panels)
    steady, deflection_max = _window(cases, (periods - 1) * Tj, Tj, panels)
    return dict(
        gain_window=np.sqrt(2 * window / Tj) / A_tau,
        gain_steady=np.sqrt(2 * steady / Tj) / A_tau,
        theta_end=theta_end,
        v_end=v_end,
        deflection_max=np.maximum(
            amplitude, deflection_max
        ),  # the steady amplitude is the exact maximum of the settled part
        steady_periods=np.where(settled, 1, 0),
        periods=periods,
    )
