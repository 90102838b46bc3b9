"""The root of an increasing function, elementwise: a vectorised, safeguarded Newton iteration.

Shared by the amplitude inversion of eq. (nr) (pipeline.model.describing_function)
and the first-harmonic balance (pipeline.solvers.first_harmonic): both solve
f(x) = 0 elementwise for an f that increases on a known bracket, over
arguments that span many decades.
"""

import numpy as np

_MAX_ITER = 200
_TINY = np.finfo(float).smallest_subnormal


def increasing_root(f, df, lo, hi, x0):
    """Root of an increasing f in [lo, hi], elementwise, to machine precision.

    Newton (x - f/f') is kept while it stays in the bracket and at least
    halves the step before last, as in Numerical Recipes' rtsafe; otherwise
    the bracket is bisected, geometrically while it spans more than a factor
    2 (a root near 0 under a law like theta^3, where Newton from above only
    shrinks the step by 2/3). A step that meets f' = 0 or f' = inf bisects
    too.

    Parameters
    ----------
    f, df : callable
        (x, i) -> f(x) and f'(x) at the flat indices i of the elements
        still iterating (x has the shape of i): converged elements drop out.
    lo, hi : ndarray
        Bracket, lo <= root <= hi, lo >= 0.
    x0 : ndarray
        Start, inside the bracket.

    Returns
    -------
    ndarray
        The roots, shape of x0.
    """
    shape = np.shape(x0)
    lo, hi, x = (np.array(np.broadcast_to(v, shape), dtype=float).ravel() for v in (lo, hi, x0))
    dx_old = hi - lo  # the step before last, and the last one
    dx_last = dx_old.copy()
    active = np.arange(x.size)
    for _ in range(_MAX_ITER):
        if active.size == 0:
            return x.reshape(shape)
        xa, la, ha = x[active], lo[active], hi[active]
        fx = f(xa, active)
        la = np.where(fx < 0, xa, la)
        ha = np.where(fx > 0, xa, ha)
        dfx = df(xa, active)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = xa - fx / dfx
        keep = (newton >= la) & (newton <= ha) & (2 * np.abs(newton - xa) <= dx_old[active])
        # a step below the last bit is convergence, unless it was lost to f' overflowing
        keep &= (newton != xa) | np.isfinite(dfx)
        wide = ha > 2 * la
        midpoint = np.where(wide, np.sqrt(np.maximum(la, _TINY)) * np.sqrt(ha), 0.5 * (la + ha))
        step = np.where(fx == 0, xa, np.where(keep, newton, midpoint))
        dx = np.abs(step - xa)
        x[active], lo[active], hi[active] = step, la, ha
        dx_old[active], dx_last[active] = dx_last[active], dx
        active = active[(fx != 0) & (dx > 4 * np.finfo(float).eps * np.abs(step))]
    raise RuntimeError(f"root finding did not converge in {_MAX_ITER} iterations")
