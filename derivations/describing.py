"""Sec. III-IV: the describing function, the Newton step and the LPV model
(eqs. df, nr, lpv)."""

import sympy as sp

from derivations import fourier, linear_sea, residues
from derivations.finding import DISCREPANCY, EXACT, Finding, is_zero, verdict_of


def b1_closed_form(S):
    """b_1 assembled from eq. (b1) and the residue integrals of eqs. (f1), (f2).

    int sin^2 = pi, int alpha/A = 2 pi alpha/A, and the integrals of b11 and
    b12 from residues.integrals().
    """
    integral = residues.integrals(S)
    root = sp.sqrt(S.alpha + S.A**2)
    sin2 = sp.integrate(sp.sin(S.phi) ** 2, (S.phi, -sp.pi, sp.pi))
    braces = (
        S.A * sin2 - 2 * sp.pi * S.alpha / S.A + S.alpha**2 * (integral["b11"] + integral["b12"]) / (2 * S.A * root)
    )
    return S.n * S.k_s * S.beta / sp.pi * braces


def printed_df_first(S):
    """Eq. (df), first form: the coefficient of sin(omega t)."""
    return S.n * S.k_s * S.beta * (S.A + 2 * S.alpha / S.A * (1 / sp.sqrt(1 + S.A**2 / S.alpha) - 1))


def printed_df(S):
    """Eq. (df), second form: N_tau(A)."""
    return S.n * S.k_s * S.beta * (1 + 2 * S.alpha / S.A**2 * (1 / sp.sqrt(1 + S.A**2 / S.alpha) - 1))


def newton_step(S, theta_i, A_tau):
    """One Newton-Raphson step on tau_mac(theta) = A_tau from theta_i."""
    tau = fourier.mac_law(S, theta_i)
    return theta_i - (tau - A_tau) / sp.diff(fourier.mac_law(S, S.theta), S.theta).subs(S.theta, theta_i)


def findings(S):
    A, alpha, c = S.A, S.alpha, S.n * S.k_s * S.beta
    b1 = b1_closed_form(S)
    first_ok = is_zero(b1 - printed_df_first(S))
    second_ok = is_zero(b1 / A - printed_df(S))
    # limits: small A is the classical cubic DF 3/4 (c/alpha) A^2; large A the linear rate c
    small = sp.series(printed_df(S), A, 0, 3).removeO()
    small_ok = is_zero(small - sp.Rational(3, 4) * c / alpha * A**2)
    large_ok = sp.limit(printed_df(S), A, sp.oo) == c

    theta_i, A_tau = sp.symbols("theta_i A_tau", positive=True)
    printed_nr = theta_i - (fourier.mac_law(S, theta_i) - A_tau) * (alpha + theta_i**2) ** 2 / (
        c * (3 * alpha + theta_i**2) * theta_i**2
    )
    nr_ok = is_zero(newton_step(S, theta_i, A_tau) - printed_nr)

    N = sp.Symbol("N_tau", positive=True)
    derived_lpv = linear_sea.transfer_function(S, N)  # eq. (seadyn) with tau_hb = N_tau(A) theta
    printed_lpv = S.K * N / (S.J_act * S.s**2 + S.D_act * S.s + S.K * N)
    lpv_as_printed = is_zero(printed_lpv - derived_lpv)
    K_solutions = sp.solve(sp.numer(sp.together(printed_lpv - derived_lpv)), S.K)
    lpv_with_K_1 = is_zero(printed_lpv.subs(S.K, 1) - derived_lpv)

    return [
        Finding(
            "df",
            "describing function of the NSEE",
            r"\tau_{ns} = n k_s \beta \left\{ A + \frac{2\alpha}{A}\left(\frac{1}{\sqrt{1 + A^2/\alpha}} - 1\right) \right\} \sin\omega t = n k_s \beta \left\{ 1 + \frac{2\alpha}{A^2}\left(\frac{1}{\sqrt{1 + A^2/\alpha}} - 1\right) \right\} \theta = N_\tau(A)\,\theta",
            sp.latex(sp.Eq(sp.Symbol("b_1"), sp.factor(b1))),
            verdict_of(first_ok and second_ok),
            "Both printed forms are exact: b_1 assembled from eq. (b1) with int sin^2 = pi and the residue "
            "integrals 2 pi/sqrt(alpha) of b11 and b12 equals the first form, and b_1/A the second. As in "
            "eq. (fe2), '=' means 'first harmonic of'. This is the DF of the Maclaurin law (eq. mac), not of "
            "eq. (tns). Limits: N -> (3/4)(n k_s beta/alpha) A^2 as A -> 0 (the classical DF of the cubic "
            "leading term) and N -> n k_s beta as A -> infinity. In floating point the printed form cancels "
            "catastrophically for small A; pipeline/model/describing_function.py uses the equal form "
            "n k_s beta u (s + 2)/(s (s + 1)^2), u = A^2/alpha, s = sqrt(1 + u).",
            checks=(
                ("b_1 from residues = first printed form", first_ok),
                ("b_1 / A = N_tau(A), second printed form", second_ok),
                ("N ~ (3/4)(n k_s beta/alpha) A^2 as A -> 0", small_ok),
                ("N -> n k_s beta as A -> oo", large_ok),
            ),
        ),
        Finding(
            "nr",
            "Newton-Raphson step for A from A_tau",
            r"A = \theta_i - \frac{\tau_{ns}(\theta_i) - A_\tau}{\tau_{ns}'(\theta_i)} = \theta_i - \frac{(\tau_{ns}(\theta_i) - A_\tau)(\alpha + \theta_i^2)^2}{n k_s \beta (3\alpha + \theta_i^2)\theta_i^2}",
            sp.latex(sp.Eq(A, sp.factor(newton_step(S, theta_i, A_tau)))),
            verdict_of(nr_ok),
            "Exact as one Newton step on tau_mac(theta) = A_tau from the table entry theta_i, with "
            "tau_mac' = n k_s beta theta^2 (3 alpha + theta^2)/(alpha + theta^2)^2. The paper takes a "
            "single step, so A carries the error of one step from theta_i (quadratic in theta_i - A); "
            "iterating converges to the root of eq. (mac). If the sampled tau_ns(theta_i) are of the exact "
            "law while tau' is the Maclaurin one, the step mixes two laws.",
            checks=(("Newton step on eq. (mac) = printed eq. (nr)", nr_ok),),
        ),
        Finding(
            "lpv",
            "LPV model of the NSEA",
            r"G(s, A) = \frac{K N_\tau(A)}{J_{act}s^2 + D_{act}s + K N_\tau(A)}",
            sp.latex(sp.Eq(sp.Symbol("G(s, A)"), derived_lpv)),
            DISCREPANCY if lpv_with_K_1 and not lpv_as_printed else EXACT,
            kind="notation",
            detail="K is never defined. Eq. (seadyn) with tau_hb = N_tau(A) theta gives eq. (seatf) with "
            "k_sea -> N_tau(A), and N_tau already carries the stiffness n k_s beta [N m/rad]; the printed "
            f"form equals it only for K = {', '.join(map(sp.sstr, K_solutions))}.",
            corrected=r"G(s, A) = \frac{N_\tau(A)}{J_{act}s^2 + D_{act}s + N_\tau(A)}",
            checks=(
                ("printed form with K = 1 equals the derived one", lpv_with_K_1),
                ("K = 1 is the only solution", K_solutions == [1]),
            ),
        ),
    ]
