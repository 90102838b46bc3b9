"""Sec. III: the integrals of b11 and b12 by residues (eqs. b11, b12, f1, f2).

z = e^{i phi} maps [-pi, pi] onto the unit circle, counter-clockwise, with
cos(phi) = (z + 1/z)/2 and d phi = -i dz / z.
"""

import sympy as sp

from derivations.finding import DISCREPANCY, Finding, is_zero, verdict_of


def c_of(S):
    """c = sqrt(alpha/A^2 + 1) > 1, the coefficient in f1 and f2."""
    return sp.sqrt(S.alpha / S.A**2 + 1)


def f1(S):
    """Integrand f1(z) of eq. (b11) as printed."""
    return 2 * sp.I / (S.z**2 + 2 * S.z * c_of(S) + 1)


def f2(S):
    """Integrand f2(z) of eq. (b12) as printed."""
    return 2 * sp.I / (S.z**2 - 2 * S.z * c_of(S) + 1)


def b11_b12(S, cos_phi):
    """b11 and b12 of eq. (b1) as functions of cos(phi)."""
    root = sp.sqrt(S.alpha + S.A**2)
    return 1 / (root + S.A * cos_phi), 1 / (root - S.A * cos_phi)


def poles(S, f):
    """The two roots of f's denominator, inside one first."""
    roots = sp.solve(sp.denom(sp.together(f)), S.z)
    # |root_in| < |root_out|: order by the real value at a sample point of
    # the (alpha, A) half-plane, then proven for all alpha, A in findings().
    return sorted(roots, key=lambda p: abs(complex(p.subs({S.alpha: 1, S.A: 1}))))


def residue_by_limit(S, f, p, q):
    """lim_{z -> p} (z - p) f(z) for f = numerator / ((z - p)(z - q)).

    The factorisation is checked first (SymPy cannot cancel z - p against a
    quadratic whose roots hold radicals); then the limit is the value of
    numerator / (z - q) at p.
    """
    num, den = sp.fraction(sp.together(f))
    if not is_zero(sp.expand(den - sp.LC(sp.Poly(den, S.z)) * (S.z - p) * (S.z - q))):
        raise ValueError("p and q are not the roots of the denominator")
    lead = sp.LC(sp.Poly(den, S.z))
    return sp.radsimp(num / (lead * (p - q)))


def findings(S):
    z, phi, A, alpha = S.z, S.phi, S.A, S.alpha
    c = c_of(S)
    u = sp.Symbol("u", positive=True)  # u = alpha / A^2

    # z = e^{i phi}: cos phi = (z + 1/z)/2 and dz/dphi = i z
    euler_ok = is_zero(((sp.exp(sp.I * phi) + sp.exp(-sp.I * phi)) / 2 - sp.cos(phi)).rewrite(sp.cos))
    dz_ok = is_zero(sp.diff(sp.exp(sp.I * phi), phi) - sp.I * sp.exp(sp.I * phi))
    cos_z = (z + 1 / z) / 2
    b11, b12 = b11_b12(S, cos_z)
    # b11 d phi = b11 (-i/z) dz must equal -(1/A) f1 dz; b12 likewise +(1/A) f2 dz.
    # sqrt(alpha + A^2) = A c for A > 0 makes both rational in z, c.
    to_c = {sp.sqrt(alpha + A**2): A * c}
    b11_ok = is_zero((b11 * (-sp.I / z)).subs(to_c) - (-f1(S) / A))
    b12_ok = is_zero((b12 * (-sp.I / z)).subs(to_c) - (f2(S) / A))

    results = []
    for label, f, sign, printed_pole, printed_value in (
        ("f1", f1(S), -1, -c + sp.sqrt(alpha / A**2), -2 * sp.pi * A / sp.sqrt(alpha)),
        ("f2", f2(S), +1, c - sp.sqrt(alpha / A**2), 2 * sp.pi * A / sp.sqrt(alpha)),
    ):
        p_in, p_out = poles(S, f)
        pole_ok = is_zero(p_in - printed_pole)
        product_ok = is_zero(sp.expand(p_in * p_out) - 1)  # Vieta: one inside iff the other outside
        # |p_out| = c + sqrt(c^2 - 1) > 1: with u = alpha/A^2, c - 1 = u/(sqrt(1+u)+1) > 0
        outside = sp.sqrt(1 + u) + sp.sqrt(u)
        margin = u / (sp.sqrt(1 + u) + 1) + sp.sqrt(u)  # = outside - 1, a sum of positive terms
        outside_ok = (
            is_zero(sp.Abs(p_out.subs(alpha, u * A**2)) - outside)
            and is_zero(margin - (outside - 1))
            and margin.is_positive is True
        )
        res_sympy = sp.radsimp(sp.residue(f, z, p_in))
        res_limit = residue_by_limit(S, f, p_in, p_out)
        contour = 2 * sp.pi * sp.I * res_limit
        results.append(
            dict(
                label=label,
                f=f,
                p_in=p_in,
                pole_ok=pole_ok,
                one_inside=product_ok and outside_ok,
                residue=res_limit,
                residue_ok=is_zero(res_sympy - res_limit),
                contour_ok=is_zero(contour - printed_value),
                limit_is_printed_value=is_zero(res_limit - printed_value),
                missing_factor=sp.radsimp(printed_value / res_limit),
                integral=sp.radsimp(sign * contour / A),
                printed_value=printed_value,
            )
        )

    def integral_finding(label, name, printed, ok_sub, sign_text):
        return Finding(
            label,
            f"integral of {name} by z = e^(i omega t)",
            printed,
            sp.latex(sp.Eq(sp.Symbol(rf"\int_{{-\pi}}^{{\pi}} {name}\, d\phi"), sp.Symbol(sign_text))),
            verdict_of(euler_ok and dz_ok and ok_sub),
            "Exact: cos(phi) = (z + 1/z)/2 and d phi = -i dz/z turn the integral of "
            f"{name} into a rational contour integral; with sqrt(alpha + A^2) = A sqrt(alpha/A^2 + 1) the "
            "printed integrand follows. The contour, written from e^{-i pi} to e^{i pi}, is the unit circle "
            "traversed once counter-clockwise.",
            checks=(
                ("(e^{i phi} + e^{-i phi})/2 = cos phi", euler_ok),
                ("dz/dphi = i z", dz_ok),
                (f"{name} dphi = printed integrand dz", ok_sub),
            ),
        )

    findings_ = [
        integral_finding(
            "b11",
            "b11",
            r"\int_{-\pi}^{\pi} b_{11} d\omega t = -\frac{1}{A} \oint \frac{2i}{z^2 + 2z\sqrt{\alpha/A^2 + 1} + 1} dz",
            b11_ok,
            r"-\frac{1}{A}\oint f_1(z)\, dz",
        ),
        integral_finding(
            "b12",
            "b12",
            r"\int_{-\pi}^{\pi} b_{12} d\omega t = \frac{1}{A} \oint \frac{2i}{z^2 - 2z\sqrt{\alpha/A^2 + 1} + 1} dz",
            b12_ok,
            r"\frac{1}{A}\oint f_2(z)\, dz",
        ),
    ]
    for res in results:
        ok = res["pole_ok"] and res["one_inside"] and res["residue_ok"] and res["contour_ok"]
        chain_as_printed = res["limit_is_printed_value"]
        verdict = DISCREPANCY if ok and not chain_as_printed else verdict_of(ok and chain_as_printed)
        lab = res["label"]
        findings_.append(
            Finding(
                lab,
                f"contour integral of {lab} by the residue theorem",
                rf"\oint {lab[0]}_{lab[1]}(z) dz = 2\pi i \,\mathrm{{Res}}({lab[0]}_{lab[1]}, p_{lab[1]}) = \lim_{{z \to p_{lab[1]}}} (z - p_{lab[1]}) {lab[0]}_{lab[1]}(z) = "
                + sp.latex(res["printed_value"]),
                rf"\mathrm{{Res}}({lab[0]}_{lab[1]}, p_{lab[1]}) = \lim_{{z \to p_{lab[1]}}} (z - p_{lab[1]}) {lab[0]}_{lab[1]}(z) = "
                + sp.latex(res["residue"])
                + rf",\quad \oint {lab[0]}_{lab[1]} dz = 2\pi i\,\mathrm{{Res}} = "
                + sp.latex(sp.radsimp(2 * sp.pi * sp.I * res["residue"])),
                verdict,
                kind="missing factor",
                detail=f"The printed chain equates 2 pi i Res({lab}, p) with lim (z - p) {lab}(z), but "
                f"that limit is the residue itself, {sp.sstr(res['residue'])}; the printed value "
                f"{sp.sstr(res['printed_value'])} is 2 pi i times it (ratio {sp.sstr(res['missing_factor'])}). "
                f"The pole p = {sp.sstr(res['p_in'])} and the final value are right. Exactly one pole lies "
                "inside the unit circle for every alpha, A > 0: the two roots multiply to 1 (Vieta) and the "
                "outer one has modulus sqrt(1 + u) + sqrt(u) > 1, u = alpha/A^2 > 0; neither lies on the "
                "circle. The integral "
                + ("of b11 is -(1/A)" if lab == "f1" else "of b12 is (1/A)")
                + f" times this: {sp.sstr(res['integral'])}.",
                corrected=rf"\oint {lab[0]}_{lab[1]}(z) dz = 2\pi i \lim_{{z \to p_{lab[1]}}} (z - p_{lab[1]}) {lab[0]}_{lab[1]}(z) = "
                + sp.latex(res["printed_value"]),
                checks=(
                    ("printed pole is the root inside the unit circle", res["pole_ok"]),
                    ("exactly one root inside the unit circle for all alpha, A > 0", res["one_inside"]),
                    ("sympy.residue = lim (z - p) f(z)", res["residue_ok"]),
                    ("2 pi i Res = printed final value", res["contour_ok"]),
                    ("lim (z - p) f(z) != printed final value (the chain as printed)", not chain_as_printed),
                ),
            )
        )
    return findings_


def integrals(S):
    """{name: closed form} of the integrals of b11 and b12 over [-pi, pi]."""
    out = {}
    for name, f, sign in (("b11", f1(S), -1), ("b12", f2(S), 1)):
        p_in, p_out = poles(S, f)
        out[name] = sp.radsimp(sign * 2 * sp.pi * sp.I * residue_by_limit(S, f, p_in, p_out) / S.A)
    return out
