"""Sec. III: the Fourier coefficients of the NSEE torque (eqs. fe, fe2, a1, a1_3, b1).

With theta = A sin(phi), phi = omega t, the Maclaurin law gives
tau(phi) = n k_s beta (A sin phi)^3 / (alpha + (A sin phi)^2).
"""

import sympy as sp

from derivations.finding import APPROXIMATION, DISCREPANCY, EXACT, Finding, is_zero, verdict_of


def mac_law(S, theta):
    """Eq. (mac) with alpha, beta as symbols, at deflection ``theta``."""
    return S.n * S.k_s * S.beta * theta**3 / (S.alpha + theta**2)


def harmonic(S, kind, m, law=None):
    """Fourier coefficient a_m or b_m of law(A sin phi), an unevaluated integral."""
    law = law or (lambda th: mac_law(S, th))
    basis = sp.cos if kind == "a" else sp.sin
    return sp.Integral(law(S.A * sp.sin(S.phi)) * basis(m * S.phi), (S.phi, -sp.pi, sp.pi)) / sp.pi


def b1_integrand_printed(S):
    """The braces of eq. (b1), with b11 and b12 as printed."""
    root = sp.sqrt(S.alpha + S.A**2)
    c = sp.cos(S.phi)
    b11, b12 = 1 / (root + S.A * c), 1 / (root - S.A * c)
    return S.A * sp.sin(S.phi) ** 2 - S.alpha / S.A + S.alpha**2 * (b11 + b12) / (2 * S.A * root)


def b1_decomposition_holds(S):
    """Prove tau sin / (n k_s beta) = braces of eq. (b1), as a rational identity.

    With sigma = sin(phi) and gamma = cos(phi) as independent symbols the
    difference, after gamma^2 -> 1 - sigma^2, is a rational function that
    must cancel to 0.
    """
    sigma, gamma = sp.symbols("sigma gamma", real=True)
    lhs = (S.A * sigma) ** 3 * sigma / (S.alpha + (S.A * sigma) ** 2)
    rhs = b1_integrand_printed(S).subs({sp.sin(S.phi): sigma, sp.cos(S.phi): gamma})
    diff = sp.together(lhs - rhs)
    num = sp.expand(sp.numer(diff)).subs(gamma**2, 1 - sigma**2)
    return sp.expand(num) == 0


def findings(S):
    phi, A = S.phi, S.A
    f = sp.Function("f")  # an arbitrary memoryless law
    law = lambda th: mac_law(S, th)  # noqa: E731

    # eq. (fe): sin^3 needs its third harmonic, which the printed series
    # (every term at the fundamental) cannot hold.
    b3_of_sin3 = sp.integrate(sp.sin(phi) ** 3 * sp.sin(3 * phi), (phi, -sp.pi, sp.pi)) / sp.pi
    series_ok = is_zero(sp.sin(phi) ** 3 - (sp.Rational(3, 4) * sp.sin(phi) - sp.Rational(1, 4) * sp.sin(3 * phi)))

    # eq. (fe2): the first-harmonic truncation drops b_3 sin(3 phi); for
    # small A the law is cubic and b_3 = -(n k_s beta/alpha) A^3/4.
    cubic = lambda th: S.n * S.k_s * S.beta / S.alpha * th**3  # noqa: E731
    b3_cubic = sp.integrate(cubic(A * sp.sin(phi)) * sp.sin(3 * phi), (phi, -sp.pi, sp.pi)) / sp.pi
    b3_small = -S.n * S.k_s * S.beta * A**3 / (4 * S.alpha)

    # a_0 = 0: the integrand is odd in phi for an odd law.
    # (SymPy's integrate does not finish on it; oddness plus the symmetric
    # interval is the proof, and tests/ cross-check it by quadrature.)
    a0_odd = is_zero(law(A * sp.sin(-phi)) + law(A * sp.sin(phi)))

    # a_1 = 0 for ANY memoryless law: phi -> pi - phi flips the integrand
    # (sin is unchanged, cos changes sign) over a full period.
    a1_any_law = is_zero(f(A * sp.sin(sp.pi - phi)) * sp.cos(sp.pi - phi) + f(A * sp.sin(phi)) * sp.cos(phi))
    a1_printed = (
        S.n * S.k_s * S.beta / sp.pi * (A * sp.sin(phi)) ** 3 * sp.cos(phi) / (S.alpha + (A * sp.sin(phi)) ** 2)
    )
    a1_integrand_ok = is_zero(a1_printed - law(A * sp.sin(phi)) * sp.cos(phi) / sp.pi)
    a1_integral = sp.integrate(law(A * sp.sin(phi)) * sp.cos(phi), (phi, -sp.pi, sp.pi))

    # eq. (a1_3): x = sin(phi) is not one-to-one on [-pi, pi], but the rule
    # int_a^b g(x(phi)) x'(phi) dphi = G(x(b)) - G(x(a)) needs only a C^1 map:
    # it is the chain rule d/dphi G(sin phi) = g(sin phi) cos phi.
    x = sp.Symbol("x", real=True)
    g = (A * x) ** 3 / (S.alpha + (A * x) ** 2)
    G = sp.integrate(g, x)
    chain_ok = is_zero(sp.diff(G.subs(x, sp.sin(phi)), phi) - g.subs(x, sp.sin(phi)) * sp.cos(phi))
    ends_ok = is_zero(G.subs(x, sp.sin(sp.pi)) - G.subs(x, sp.sin(-sp.pi)))

    b1_ok = b1_decomposition_holds(S)
    b1_first_line = is_zero(
        law(A * sp.sin(phi)) * sp.sin(phi)
        - S.n * S.k_s * S.beta * (A * sp.sin(phi)) ** 4 / A / (S.alpha + (A * sp.sin(phi)) ** 2)
    )

    return [
        Finding(
            "fe",
            "Fourier series of the torque",
            r"\tau_{ns}(t) = \frac{a_0}{2} + \sum_{n=1}^{\infty} (a_n \cos \omega t + b_n \sin \omega t)",
            r"\tau_{ns}(t) = \frac{a_0}{2} + \sum_{m=1}^{\infty} (a_m \cos m\omega t + b_m \sin m\omega t)",
            DISCREPANCY if b3_of_sin3 != 0 and series_ok else EXACT,
            kind="typo",
            detail="The harmonic index is missing from the arguments (every printed term oscillates at "
            "omega, so the sum collapses to one sinusoid and cannot hold the higher harmonics); and n "
            "already names the number of springs. Witness: sin^3(phi) = (3/4) sin(phi) - (1/4) sin(3 phi) "
            f"has b_3 = {sp.sstr(b3_of_sin3)}, which no sum of fundamentals reproduces.",
            corrected=r"\tau_{ns}(t) = \frac{a_0}{2} + \sum_{m=1}^{\infty} (a_m \cos m\omega t + b_m \sin m\omega t)",
            checks=(("sin^3 = 3/4 sin - 1/4 sin 3phi", series_ok), ("b_3 of sin^3 != 0", b3_of_sin3 != 0)),
        ),
        Finding(
            "fe2",
            "first-harmonic truncation",
            r"\tau_{ns}(t) = a_1 \cos \omega t + b_1 \sin \omega t",
            r"\tau_{ns}(t) \approx a_1 \cos \omega t + b_1 \sin \omega t",
            APPROXIMATION,
            "The describing-function approximation: it drops every harmonic above the first, so '=' "
            "reads '~'. a_0 = 0 (odd law) and, with an odd law, the even harmonics vanish too; the "
            "leading neglected term is b_3 sin(3 omega t), for small A "
            f"b_3 = {sp.sstr(sp.factor(b3_cubic))} + O(A^5) (the cubic leading term of eq. mac).",
            checks=(
                ("a_0 integrand odd in phi (Maclaurin law)", a0_odd),
                ("b_3 of the cubic term = -(n k_s beta/alpha) A^3/4", is_zero(b3_cubic - b3_small)),
            ),
        ),
        Finding(
            "a1",
            "cosine coefficient",
            r"a_1 = \frac{n k_s \beta}{\pi} \int_{-\pi}^{\pi} \frac{(A \sin \omega t)^3 \cos \omega t}{\alpha + (A \sin \omega t)^2} d\omega t",
            sp.latex(harmonic(S, "a", 1)),
            verdict_of(a1_integrand_ok),
            "Eq. (mac) at theta = A sin(omega t) in the cosine coefficient: exact. It vanishes for any memoryless law, odd or not: phi -> pi - phi leaves sin(phi) and flips cos(phi), so the integrand is odd about phi = pi/2 over a full period.",
            checks=(
                ("printed integrand = tau_mac(A sin) cos / pi", a1_integrand_ok),
                ("f(A sin(pi - phi)) cos(pi - phi) = -f(A sin phi) cos phi for any f", a1_any_law),
                ("a_1 = 0 by SymPy's integration", a1_integral == 0),
            ),
        ),
        Finding(
            "a1_3",
            "a_1 = 0 by the substitution x = sin(omega t)",
            r"a_1 = \frac{n k_s \beta}{\pi} \int_{\sin(-\pi)}^{\sin \pi} \frac{(Ax)^3}{\alpha + (Ax)^2} dx = 0",
            r"\int_{-\pi}^{\pi} g(\sin\phi)\cos\phi\, d\phi = G(\sin\pi) - G(\sin(-\pi)) = 0,\quad G' = g",
            verdict_of(chain_ok and ends_ok),
            "The argument holds. x = sin(phi) is not one-to-one on [-pi, pi], but the substitution rule "
            "int_a^b g(x(phi)) x'(phi) dphi = int_{x(a)}^{x(b)} g(x) dx needs only x(phi) continuously "
            "differentiable and g continuous on its range: it is the chain rule for G(x(phi)) with G' = g. "
            "Here G = " + sp.sstr(G) + " and both limits are sin(+-pi) = 0. The symmetry phi -> pi - phi "
            "(eq. a1) is a second, law-independent proof.",
            checks=(("d/dphi G(sin phi) = g(sin phi) cos phi", chain_ok), ("G(sin pi) = G(sin(-pi))", ends_ok)),
        ),
        Finding(
            "b1",
            "sine coefficient, decomposed",
            r"b_1 = \frac{n k_s \beta}{\pi} \int_{-\pi}^{\pi} \left\{ A \sin^2 \omega t - \frac{\alpha}{A} + \frac{\alpha^2 (b_{11} + b_{12})}{2A\sqrt{\alpha + A^2}} \right\} d\omega t",
            r"\frac{(A\sin\phi)^3 \sin\phi}{\alpha + A^2\sin^2\phi} = A\sin^2\phi - \frac{\alpha}{A} + \frac{\alpha^2/A}{\alpha + A^2 \sin^2\phi}",
            verdict_of(b1_ok and b1_first_line),
            "Polynomial division in sin^2: A^3 s^4 = (A s^2 - alpha/A)(alpha + A^2 s^2) + alpha^2/A; and "
            "b_11 + b_12 = 2 sqrt(alpha + A^2)/(alpha + A^2 sin^2(phi)) by cos^2 = 1 - sin^2, so the "
            "printed remainder alpha^2 (b_11 + b_12)/(2 A sqrt(alpha + A^2)) is alpha^2/(A (alpha + A^2 sin^2)).",
            checks=(
                ("tau_mac(A sin) sin = n k_s beta (A sin)^4 / (A (alpha + A^2 sin^2))", b1_first_line),
                ("braces of eq. (b1) = integrand, as a rational identity in sin, cos", b1_ok),
            ),
        ),
    ]
