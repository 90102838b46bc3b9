"""Sec. III: the approximate torque law of eq. (mac), and what it approximates.

Eq. (mac) is not the Maclaurin series of eq. (tns) in theta, although the
paper calls it one (an erratum: the theta^5 coefficients differ; that
series is a polynomial). It is what three replacements give, each of which agrees
with the exact expression to its first non-trivial order:

1. sin(theta) -> theta and cos(theta) -> 1 - theta^2/2, so that
   l_s^2 -> d^2 (1 + 2x), with d = R - r and x = theta^2 / alpha;
2. 1 - d/l_s = (l_s^2 - d^2) / (l_s^2 + l_s d) -> (l_s^2 - d^2) / (l_s^2 + d^2),
   i.e. l_s d -> d^2; equivalently d/l_s = (1 + 2x)^(-1/2) -> 1/(1 + x),
   both 1 - x + O(x^2).
"""

import sympy as sp

from derivations import geometry
from derivations.finding import DISCREPANCY, Finding, is_zero

ORDER = 7  # series in theta up to, not including, theta^7


def alpha_beta(S):
    """alpha = 2 (R - r)^2/(R r) and beta = R r, as defined above eq. (mac)."""
    return 2 * (S.R - S.r) ** 2 / (S.R * S.r), S.R * S.r


def printed_mac(S):
    """Eq. (mac) as printed, with alpha and beta written out."""
    alpha, beta = alpha_beta(S)
    return S.n * S.k_s * beta * S.theta**3 / (alpha + S.theta**2)


def replacement_route(S):
    """Eq. (tns) after replacements 1 and 2 of the module docstring."""
    d = S.R - S.r
    l2 = S.R**2 + S.r**2 - 2 * S.R * S.r * (1 - S.theta**2 / 2)  # step 1 in eq. (ls)
    one_minus_d_over_l = (l2 - d**2) / (l2 + d**2)  # step 2
    return S.n * S.k_s * S.R * S.r * one_minus_d_over_l * S.theta  # step 1: sin -> theta


def series_coefficients(S, expr):
    """{power: coefficient} of the Maclaurin series of expr in theta, R = r + d."""
    e = expr.subs(S.R, S.r + S.d)
    ser = sp.series(e, S.theta, 0, ORDER).removeO()
    return {p: sp.factor(ser.coeff(S.theta, p)) for p in range(ORDER)}


def _over_d2(S, expr):
    """expr = p(R, r) / (R - r)^2 written as 'p(R, r)/(R - r)^2' (prints tidily)."""
    p = sp.factor(sp.expand(sp.cancel(expr * S.d**2)).subs(S.d, S.R - S.r))
    return f"({sp.sstr(sp.expand(p))})/(R - r)^2"


def relative_corrections(S):
    """theta^2 coefficient of tau / (n k_s beta theta^3 / alpha), exact and eq. (mac).

    Both laws are n k_s beta theta^3/alpha (1 + c theta^2 + O(theta^4));
    returns (c_exact, c_mac) as expressions in r and d = R - r.
    """
    exact = series_coefficients(S, geometry.printed_torque(S))
    approx = series_coefficients(S, printed_mac(S))
    return sp.cancel(exact[5] / exact[3]), sp.cancel(approx[5] / approx[3])


def leading_error(S):
    """Leading relative error (tau_mac - tau_ns)/tau_ns as theta -> 0.

    Returns
    -------
    sympy.Expr
        c theta^2, c in r and d = R - r.
    """
    c_exact, c_mac = relative_corrections(S)
    return sp.factor(c_mac - c_exact) * S.theta**2


def theta5_coefficients(S):
    """(exact, eq. mac) theta^5 coefficients of the Maclaurin series in theta, in R and r.

    Both series start n k_s R^2 r^2 / (2 (R - r)^2) theta^3; at theta^5 eq.
    (tns) has -n k_s R^2 r^2 (R^2 + R r + r^2) / (8 (R - r)^4) and eq. (mac)
    -n k_s R^3 r^3 / (4 (R - r)^4).
    """
    d = S.R - S.r
    return (
        -S.n * S.k_s * S.R**2 * S.r**2 * (S.R**2 + S.R * S.r + S.r**2) / (8 * d**4),
        -S.n * S.k_s * S.R**3 * S.r**3 / (4 * d**4),
    )


def findings(S):
    route_ok = is_zero(replacement_route(S) - printed_mac(S))
    x = sp.Symbol("x", positive=True)
    step2_order = sp.series((1 + 2 * x) ** sp.Rational(-1, 2) - 1 / (1 + x), x, 0, 2).removeO() == 0
    exact = series_coefficients(S, geometry.printed_torque(S))
    approx = series_coefficients(S, printed_mac(S))
    agree = [p for p in range(ORDER) if is_zero(exact[p] - approx[p])]
    first_disagreement = min(p for p in range(ORDER) if p not in agree)
    c_exact, c_mac = relative_corrections(S)
    relative = leading_error(S)
    # (R^2 - R r + r^2) = (R - r/2)^2 + 3 r^2/4 > 0: the sign of the error
    numerator = sp.expand(sp.cancel(relative / S.theta**2 * 4 * S.d**2).subs(S.d, S.R - S.r))
    positive_ok = is_zero(numerator - ((S.R - S.r / 2) ** 2 + 3 * S.r**2 / 4))
    # the theta^5 coefficients as stated (series taken with R = r + d)
    t5_exact, t5_mac = (c.subs(S.R, S.r + S.d) for c in theta5_coefficients(S))
    t3 = S.n * S.k_s * S.R**2 * S.r**2 / (2 * (S.R - S.r) ** 2)
    coefficients_ok = (
        is_zero(exact[5] - t5_exact) and is_zero(approx[5] - t5_mac) and is_zero(exact[3] - t3.subs(S.R, S.r + S.d))
    )
    return [
        Finding(
            "mac",
            "approximate torque law",
            r"\tau_{ns} = n k_s \beta \frac{\theta^3}{\alpha + \theta^2},\quad \alpha = \frac{2(R-r)^2}{Rr},\ \beta = Rr",
            sp.latex(sp.factor(sp.cancel(replacement_route(S)))),
            DISCREPANCY,
            "The paper calls eq. (mac) a Maclaurin expansion of eq. (tns); it is not one. The Maclaurin series of eq. (tns) is "
            "n k_s R^2 r^2/(2 (R - r)^2) theta^3 - n k_s R^2 r^2 (R^2 + R r + r^2)/(8 (R - r)^4) theta^5 + O(theta^7), "
            "while eq. (mac)'s is n k_s R^2 r^2/(2 (R - r)^2) theta^3 - n k_s R^3 r^3/(4 (R - r)^4) theta^5 + O(theta^7): "
            "the theta^3 terms agree, the theta^5 coefficients differ by the factor 2 R r/(R^2 + R r + r^2) < 1 (eq. mac has the smaller one). "
            "In the bracket form n k_s beta theta^3/alpha "
            f"(1 - {_over_d2(S, -c_exact)} theta^2 + O(theta^4)) for eq. (tns) against "
            f"(1 - {_over_d2(S, -c_mac)} theta^2 + O(theta^4)) for eq. (mac). Eq. (mac) follows exactly from eq. (tns) by "
            "sin(theta) -> theta, cos(theta) -> 1 - theta^2/2 and d/l_s = (1 + 2x)^(-1/2) -> 1/(1 + x) "
            "(x = theta^2/alpha, d = R - r), each exact to first order: a rational approximation, exact at "
            f"O(theta^{first_disagreement - 2}) and first different at theta^{first_disagreement}, with relative error "
            f"(tau_mac - tau_ns)/tau_ns = {_over_d2(S, relative / S.theta**2)} theta^2 + O(theta^4), positive "
            "(eq. mac overestimates the torque).",
            kind="misnomer",
            corrected=(
                r"\tau_{ns} \approx n k_s \beta \frac{\theta^3}{\alpha + \theta^2}\ \text{(an approximation; the Maclaurin series is)}\ "
                r"\tau_{ns} = \frac{n k_s R^2 r^2}{2 (R-r)^2}\theta^3 - \frac{n k_s R^2 r^2 (R^2 + R r + r^2)}{8 (R-r)^4}\theta^5 + O(\theta^7)"
            ),
            checks=(
                ("replacements 1-2 applied to eq. (tns) give eq. (mac) exactly", route_ok),
                ("(1 + 2x)^(-1/2) and 1/(1 + x) agree to O(x^2)", step2_order),
                ("series agree through theta^4 and differ at theta^5", first_disagreement == 5),
                ("the theta^3 and theta^5 coefficients are the stated ones", coefficients_ok),
                ("4 (R - r)^2 x relative error / theta^2 = (R - r/2)^2 + 3 r^2/4 > 0", positive_ok),
            ),
        )
    ]


def design_range_errors(S, values, tau_max, points=200):
    """Relative error of eq. (mac) over the design range, in 30-digit mpmath.

    The design range is [0, theta_d], theta_d the exact deflection (eq. tns)
    at torque ``tau_max``, found by mpmath's root finder on the printed law.

    Parameters
    ----------
    S : SimpleNamespace
        From derivations.symbols.paper_symbols().
    values : dict
        {symbol: number} for n, k_s, R, r (SI); tau_max must be below the
        torque peak.
    tau_max : float
        Largest torque amplitude [N m].

    Returns
    -------
    theta_d : mpf
    rows : list of (theta, relative error) at theta_d/4, theta_d/2, 3 theta_d/4, theta_d
        and at every multiple of 0.05 rad up to the first one past theta_d.
    worst : (theta, relative error)
        The largest relative error on a uniform grid of ``points`` over (0, theta_d].
    """
    import mpmath as mp

    with mp.workdps(30):
        tau = sp.lambdify(S.theta, geometry.printed_torque(S).subs(values), "mpmath")
        mac = sp.lambdify(S.theta, printed_mac(S).subs(values), "mpmath")
        # bracket the first crossing of tau_max on a grid, then refine
        grid = [mp.pi * k / 512 for k in range(513)]
        j = next(k for k, t in enumerate(grid) if tau(t) >= tau_max)
        theta_d = mp.findroot(lambda t: tau(t) - tau_max, (grid[j - 1], grid[j]), solver="anderson")
        err = lambda t: mac(t) / tau(t) - 1  # noqa: E731
        marks = sorted(
            {
                *(theta_d * k / 4 for k in (1, 2, 3, 4)),
                *(mp.mpf("0.05") * k for k in range(1, int(mp.ceil(theta_d / 0.05)) + 1)),
            }
        )
        rows = [(t, err(t)) for t in marks]
        grid = [theta_d * (k + 1) / points for k in range(points)]
        worst = max(((t, err(t)) for t in grid), key=lambda row: abs(row[1]))
    return theta_d, rows, worst
