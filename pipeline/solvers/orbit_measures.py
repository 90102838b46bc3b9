"""What a multi-harmonic orbit measures: its time samples, gain, stiffness, deflection and start state.

Each orbit is measured at its own harmonic count H (the highest odd harmonic
with a nonzero coefficient), on the oversampled grid of the omitted-harmonic
check (pipeline.solvers.harmonic_balance).

Its parameters (problem, x, X, omega) are pipeline.solvers.harmonic_balance's.
"""

from dataclasses import replace

import numpy as np

from pipeline.solvers import balance_kernel
from pipeline.solvers.harmonic_balance import CHECK_OVERSAMPLING, law_samples, time_samples


def own_harmonics(X):
    """H of each row of X: its highest odd harmonic with a nonzero coefficient (1 for a zero row).

    Returns
    -------
    ndarray of int, shape (n,)
    """
    X = np.atleast_2d(X)
    nonzero = (X[:, 0::2] != 0) | (X[:, 1::2] != 0)
    return np.where(nonzero.any(axis=1), nonzero.shape[1] - np.argmax(nonzero[:, ::-1], axis=1), 1)


def _per_harmonics(problem, X, evaluate, outputs=1):
    """evaluate(problem at H, X's rows at H) for each row's own H, in X's row order.

    A row's orbit is the same at its own H as zero-padded to a larger one,
    and sampling it at its own H's sample count costs less. ``evaluate``
    returns one array, or ``outputs`` of them (then so does this, stacked).
    """
    X = np.atleast_2d(X)
    out = np.empty((outputs, X.shape[0]))
    own = own_harmonics(X)
    for h in np.unique(own):
        sel = own == h
        out[:, sel] = evaluate(replace(problem, harmonics=int(h)), X[sel, : 2 * h])
    return out[0] if outputs == 1 else out


def _check_samples(p, X_h):
    """theta(t) of each row on the oversampled grid the orbit's measures read."""
    return time_samples(p, X_h, CHECK_OVERSAMPLING * p.samples)


def _torque_rms(p, theta):
    return np.sqrt(np.mean(law_samples(p.nsee, theta) ** 2, axis=1))


def _stiffness_mean(p, theta):
    return law_samples(p.nsee, theta, stiffness=True).mean(axis=1)


def _peak(p, X_h, theta):
    out = np.empty(X_h.shape[0])
    balance_kernel.trig_peak(np.ascontiguousarray(X_h), np.ascontiguousarray(theta), p.orders.astype(float), out)
    return out


def orbit_measures(problem, X, stiffness=True):
    """(gain_rms, deflection_amplitude, mean_stiffness) of each row of X, from one set of samples of each orbit.

    Parameters
    ----------
    stiffness : bool, optional
        Whether to average k_ns too (else the third is None).

    Returns
    -------
    (ndarray, ndarray, ndarray or None)
        Each shape (n,): the gain (dimensionless), max |theta| [rad] and k_m [N m/rad].
    """

    def measures(p, X_h):
        theta = _check_samples(p, X_h)
        return (_torque_rms(p, theta), _peak(p, X_h, theta)) + ((_stiffness_mean(p, theta),) if stiffness else ())

    out = _per_harmonics(problem, X, measures, outputs=3 if stiffness else 2)
    return out[0] / (problem.A_tau / np.sqrt(2)), out[1], out[2] if stiffness else None


def initial_state(problem, X, omega):
    """(theta(0), theta'(0)) of each periodic orbit: where a simulation starts.

    Returns
    -------
    (ndarray, ndarray)
        theta(0) [rad] and theta'(0) [rad/s], shape (n,).
    """
    k = problem.orders
    return X[:, 0::2].sum(axis=1), (X[:, 1::2] * k).sum(axis=1) * omega


def gain_rms(problem, X):
    """RMS(tau_ns(theta)) / RMS(A_tau sin): the steady-state gain of Sec. IV.

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless.
    """
    return _per_harmonics(problem, X, lambda p, X_h: _torque_rms(p, _check_samples(p, X_h))) / (
        problem.A_tau / np.sqrt(2)
    )


def mean_stiffness(problem, X):
    """k_ns(theta(t)) averaged over the period [N m/rad]: how the orbit restores a mean offset.

    A small offset delta of the mean deflection obeys, averaged over the
    period, J delta'' + D delta' + k_m delta = 0 with k_m this average; at
    small amplitude k_m is tiny (the NSEE has no stiffness at theta = 0),
    and delta decays with the slow rate ~ k_m / D.

    Returns
    -------
    ndarray, shape (n,)
        k_m [N m/rad].
    """
    return _per_harmonics(problem, X, lambda p, X_h: _stiffness_mean(p, _check_samples(p, X_h)))


def deflection_amplitude(problem, X):
    """max |theta(t)| [rad] over the period, to rounding.

    The largest sample, then Newton on theta'(tau) = 0 from it: the
    maximum of the trigonometric polynomial itself, so it does not depend
    on the sample count (nor on zero padding to a larger H).
    Compiled: pipeline.solvers.balance_kernel.trig_peak.

    Returns
    -------
    ndarray, shape (n,)
        [rad].
    """
    return _per_harmonics(problem, X, lambda p, X_h: _peak(p, X_h, _check_samples(p, X_h)))
