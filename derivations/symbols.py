"""The paper's symbols, with the assumptions the derivations rely on."""

from types import SimpleNamespace

import sympy as sp


def paper_symbols():
    """Every symbol of Secs. II-IV, declared once with its assumptions.

    Returns
    -------
    SimpleNamespace
        theta (real deflection), R, r, k_s, n (positive; R > r is imposed
        where needed by writing R = r + d with d > 0), alpha, beta, A
        (positive), phi = omega t (real), z (complex), s (Laplace variable),
        t (time), J_act, D_act, k_sea (positive), and the notation symbols
        the paper uses without defining: J_sea, K.
    """
    pos = dict(positive=True)
    return SimpleNamespace(
        theta=sp.Symbol("theta", real=True),
        R=sp.Symbol("R", **pos),
        r=sp.Symbol("r", **pos),
        d=sp.Symbol("d", **pos),  # d = R - r > 0
        k_s=sp.Symbol("k_s", **pos),
        n=sp.Symbol("n", positive=True, integer=True),
        alpha=sp.Symbol("alpha", **pos),
        beta=sp.Symbol("beta", **pos),
        A=sp.Symbol("A", **pos),
        phi=sp.Symbol("phi", real=True),
        z=sp.Symbol("z"),
        s=sp.Symbol("s"),
        t=sp.Symbol("t", **pos),
        J_act=sp.Symbol("J_act", **pos),
        D_act=sp.Symbol("D_act", **pos),
        k_sea=sp.Symbol("k_sea", **pos),
        J_sea=sp.Symbol("J_sea", **pos),
        K=sp.Symbol("K", **pos),
        omega=sp.Symbol("omega", **pos),
    )
