"""Root finding on one bracket, shared by the solvers.

``bracketed_root``: Brent's method on one bracket, which answers None
instead of raising where the bracket holds no root it can reach (no sign
change, or a point where f is not finite: a gap of the curve between two
samples), so that every caller records a status.
"""

import numpy as np
from scipy.optimize import brentq


class _NotFinite(Exception):
    """f met a NaN or an infinity inside the bracket."""


def bracketed_root(f, lo, hi, xtol):
    """The root of f in [lo, hi] by Brent's method, or None.

    None where f(lo) and f(hi) have one sign, or f is not finite at lo, at
    hi or at any point Brent's method tries: then the bracket spans a gap
    of f's domain (a root that stops existing between two samples), and no
    root in it can be trusted.

    Parameters
    ----------
    f : callable
        float -> float.
    lo, hi : float
        The bracket, in either order.
    xtol : float
        Absolute tolerance on the root.

    Returns
    -------
    float or None
    """

    def finite(x):
        y = float(f(x))
        if not np.isfinite(y):
            raise _NotFinite
        return y

    try:
        ends = {lo: finite(lo), hi: finite(hi)}
        if np.sign(ends[lo]) * np.sign(ends[hi]) > 0:
            return None
        # Brent starts from the two ends: their values are not computed again
        return float(brentq(lambda x: ends[x] if x in ends else finite(x), lo, hi, xtol=xtol))
    except _NotFinite:
        return None
