"""Sec. II-B: spring length, force, torque and stiffness (eqs. ls, Fs, tns, kns).

Bar R points along x; bar r is deflected by theta. Each spring joins the
bar tips P = (R, 0) and Q = (r cos theta, r sin theta).
"""

import sympy as sp

from derivations.finding import Finding, is_zero, verdict_of


def tips(S):
    """Bar-tip positions P (on R) and Q (on r) at deflection theta."""
    P = sp.Matrix([S.R, 0])
    Q = sp.Matrix([S.r * sp.cos(S.theta), S.r * sp.sin(S.theta)])
    return P, Q


def spring_length(S):
    """l_s = |P - Q|, from the bar-tip positions (law of cosines)."""
    P, Q = tips(S)
    return sp.sqrt(sp.trigsimp(sp.expand((P - Q).dot(P - Q))))


def printed_spring_length(S):
    """Eq. (ls) as printed."""
    return sp.sqrt(S.R**2 + S.r**2 - 2 * S.R * S.r * sp.cos(S.theta))


def spring_force(S):
    """Eq. (Fs): Hooke's law with rest length R - r."""
    return S.k_s * (spring_length(S) - (S.R - S.r))


def torque_from_forces(S):
    """tau_ns as the moment of n spring forces about O.

    Each spring pulls Q towards P with F_s (P - Q)/l_s; the torque it puts
    on bar r is Q x F (z component). The element transmits the opposite
    (the spring torque resists the deflection), hence the minus sign.
    """
    P, Q = tips(S)
    l_s = spring_length(S)
    F = spring_force(S) * (P - Q) / l_s
    return -S.n * (Q[0] * F[1] - Q[1] * F[0])


def torque_from_energy(S):
    """tau_ns = dU/dtheta, U = n k_s (l_s - (R - r))^2 / 2: a second route."""
    U = S.n * S.k_s * (spring_length(S) - (S.R - S.r)) ** 2 / 2
    return sp.diff(U, S.theta)


def printed_torque(S):
    """Eq. (tns), right-hand form as printed."""
    return S.n * S.k_s * S.R * S.r * (1 - (S.R - S.r) / printed_spring_length(S)) * sp.sin(S.theta)


def stiffness(S):
    """Eq. (kns): k_ns = d tau_ns / d theta, closed form."""
    return sp.diff(printed_torque(S), S.theta)


def stiffness_closed_form(S):
    """k_ns = n k_s R r [cos(theta)(1 - d/l_s) + d R r sin^2(theta)/l_s^3], d = R - r."""
    l_s = printed_spring_length(S)
    d = S.R - S.r
    return S.n * S.k_s * S.R * S.r * (sp.cos(S.theta) * (1 - d / l_s) + d * S.R * S.r * sp.sin(S.theta) ** 2 / l_s**3)


def findings(S):
    l_ok = is_zero(spring_length(S) - printed_spring_length(S))
    R_gt_r = {S.R: S.r + S.d}  # R > r, as the paper's design has
    rest_ok = is_zero(spring_length(S).subs(S.theta, 0).subs(R_gt_r) - S.d)
    # l_s^2 - (R - r)^2 = 2 R r (1 - cos theta) >= 0: never shorter than at rest
    stretch_ok = is_zero(printed_spring_length(S) ** 2 - (S.R - S.r) ** 2 - 2 * S.R * S.r * (1 - sp.cos(S.theta)))
    moment_arm = S.R * S.r * sp.sin(S.theta) / printed_spring_length(S)
    middle = S.n * spring_force(S) * moment_arm  # n F_s R r sin(theta) / l_s
    force_ok = is_zero(torque_from_forces(S) - middle)
    energy_ok = is_zero(torque_from_energy(S) - middle)
    printed_ok = is_zero(middle - printed_torque(S))
    k_ok = is_zero(stiffness(S) - stiffness_closed_form(S))
    return [
        Finding(
            "ls",
            "spring length",
            r"l_s = \sqrt{R^2 + r^2 - 2Rr\cos\theta}",
            sp.latex(spring_length(S)),
            verdict_of(l_ok),
            "Law of cosines: |P - Q| for the bar tips P = (R, 0), Q = (r cos theta, r sin theta); at theta = 0 it is R - r (|R - r| with R > r), the springs' rest length.",
            checks=(("|P - Q| = printed l_s", l_ok), ("l_s(0) = R - r for R > r", rest_ok)),
        ),
        Finding(
            "Fs",
            "spring tension",
            r"F_s = k_s \{ l_s - (R-r) \}",
            sp.latex(spring_force(S)),
            verdict_of(stretch_ok),
            "Hooke's law with rest length R - r, by definition. Since l_s >= R - r for every theta, the springs are never compressed: a tension-only spring needs no slack model.",
            checks=(("l_s^2 - (R - r)^2 = 2 R r (1 - cos theta) >= 0", stretch_ok),),
        ),
        Finding(
            "tns",
            "output torque of the NSEE",
            r"\tau_{ns} = nF_s \frac{Rr \sin\theta}{l_s} = nk_sRr \left(1 - \frac{R-r}{\sqrt{R^2 + r^2 - 2Rr \cos\theta}}\right) \sin\theta",
            sp.latex(sp.factor(printed_torque(S))),
            verdict_of(force_ok and energy_ok and printed_ok),
            "Two routes agree: the moment Q x F of the n spring forces about O, and dU/dtheta of the spring energy U = n k_s (l_s - (R - r))^2 / 2. The moment arm is R r sin(theta) / l_s (twice the area of triangle OPQ over its side PQ).",
            checks=(
                ("moment of spring forces = n F_s R r sin(theta)/l_s", force_ok),
                ("dU/dtheta = n F_s R r sin(theta)/l_s", energy_ok),
                ("n F_s R r sin(theta)/l_s = printed right-hand side", printed_ok),
            ),
        ),
        Finding(
            "kns",
            "stiffness of the NSEE",
            r"k_{ns}(\theta) = \frac{d\tau_{ns}(\theta)}{d\theta}",
            sp.latex(stiffness_closed_form(S)),
            verdict_of(k_ok),
            "Differentiating eq. (tns), with d l_s/d theta = R r sin(theta)/l_s. k_ns(0) = 0: the element has zero stiffness at zero deflection.",
            checks=(
                ("d tau_ns/d theta = closed form", k_ok),
                ("k_ns(0) = 0", is_zero(stiffness_closed_form(S).subs(S.theta, 0).subs(R_gt_r))),
            ),
        ),
    ]
