"""Sec. III-IV, symbolically: eqs. df, nr, lpv, and the pipeline's forms of them."""

import sympy as sp

from derivations import describing
from derivations.finding import DISCREPANCY, EXACT, is_zero
from derivations.symbols import paper_symbols
from pipeline.model import linear_sea_relations as numeric_sea
from pipeline.model.describing_function import describing_function_maclaurin

S = paper_symbols()
A, alpha, c = S.A, S.alpha, S.n * S.k_s * S.beta


def test_df_both_printed_forms():
    # eq. (df): b_1 = n k_s beta {A + 2 alpha/A (1/sqrt(1 + A^2/alpha) - 1)}, N = b_1 / A
    b1 = describing.b1_closed_form(S)
    first = c * (A + 2 * alpha / A * (1 / sp.sqrt(1 + A**2 / alpha) - 1))
    assert is_zero(b1 - first)
    assert is_zero(b1 / A - c * (1 + 2 * alpha / A**2 * (1 / sp.sqrt(1 + A**2 / alpha) - 1)))


def test_nr_is_one_newton_step():
    # eq. (nr): theta_i - (tau - A_tau)(alpha + theta_i^2)^2 / (n k_s beta (3 alpha + theta_i^2) theta_i^2)
    th, A_tau = sp.symbols("theta_i A_tau", positive=True)
    tau = c * th**3 / (alpha + th**2)
    printed = th - (tau - A_tau) * (alpha + th**2) ** 2 / (c * (3 * alpha + th**2) * th**2)
    assert is_zero(describing.newton_step(S, th, A_tau) - printed)


def test_erratum_lpv_undefined_K(findings):
    N = sp.Symbol("N_tau", positive=True)
    printed = S.K * N / (S.J_act * S.s**2 + S.D_act * S.s + S.K * N)
    derived = N / (S.J_act * S.s**2 + S.D_act * S.s + N)
    assert not is_zero(printed - derived)
    assert sp.solve(sp.numer(sp.together(printed - derived)), S.K) == [1]
    assert findings["lpv"].verdict == DISCREPANCY and findings["lpv"].kind == "notation"


def test_verdicts(findings):
    assert findings["df"].verdict == EXACT and findings["nr"].verdict == EXACT


def test_pipeline_df_is_eq_df():
    # The stable form in pipeline/model/describing_function.py equals eq. (df); with
    # s = sqrt(1 + A^2/alpha) both sides are rational in s.
    sym = type("Sym", (), {"alpha": alpha, "torque_scale": c})()
    ours = describing_function_maclaurin(sym, A, xp=sp)
    s = sp.Symbol("s", positive=True)
    to_s = {A: sp.sqrt(alpha * (s**2 - 1))}
    assert sp.cancel((describing.printed_df(S) - ours).subs(to_s)) == 0


def test_pipeline_lpv_is_seatf_with_N():
    N = sp.Symbol("N_tau", positive=True)
    assert is_zero(numeric_sea.transfer_function(S.s, S.J_act, S.D_act, N) - N / (S.J_act * S.s**2 + S.D_act * S.s + N))
