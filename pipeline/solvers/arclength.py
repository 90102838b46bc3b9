"""The pseudo-arclength corrector and tangent, shared by every continuation.

For a curve system(y) = 0 (n equations, n + 1 unknowns; ``system(y)``
returns the residual and its n x (n + 1) Jacobian), a point is corrected
from a predictor y_pred by Newton on the residual bordered with the
arclength condition t . (y - y_pred) = 0, and the unit tangent solves the
Jacobian bordered with the previous tangent (which fixes its orientation).
Used by pipeline.solvers.harmonic_balance (in omega) and pipeline.solvers.two_parameter (in
the (A_tau, omega) plane); pipeline.solvers.balance_kernel.arclength_correct is
this corrector compiled, for the multi-harmonic balance of the NSEE's own
law.
"""

import numpy as np


def correct(system, y_pred, t, tol, max_iter):
    """Newton from y_pred on system(y) = 0, t . (y - y_pred) = 0.

    Parameters
    ----------
    system : callable
        y -> (F (n,), G (n, n + 1)).
    y_pred : ndarray, shape (n + 1,)
        The predictor.
    t : ndarray, shape (n + 1,)
        The tangent the step was taken along.
    tol : float
        Norm of the bordered residual that counts as converged.
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    (ndarray or None, int)
        The corrected point (None where Newton fails) and the iterations it took.
    """
    y = y_pred.copy()
    for it in range(1, max_iter + 1):
        F, G = system(y)
        F = np.concatenate([F, [t @ (y - y_pred)]])
        if not np.all(np.isfinite(F)):
            return None, it
        if np.linalg.norm(F) <= tol:
            return y, it
        try:
            y = y - np.linalg.solve(np.vstack([G, t]), F)
        except np.linalg.LinAlgError:
            return None, it
    return None, max_iter


def tangent(system, y, previous):
    """The unit tangent of the curve at y, oriented along ``previous``.

    Parameters
    ----------
    system : callable
        y -> (F (n,), G (n, n + 1)).
    y : ndarray, shape (n + 1,)
        A point of the curve.
    previous : ndarray, shape (n + 1,)
        The previous tangent (or a direction to start along).

    Returns
    -------
    ndarray, shape (n + 1,)
    """
    _, G = system(y)
    t = np.linalg.solve(np.vstack([G, previous]), np.concatenate([np.zeros(G.shape[0]), [1.0]]))
    return t / np.linalg.norm(t)
