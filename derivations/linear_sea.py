"""Sec. II-A: the linear SEA (eqs. ksea, seadyn, seatf, wsat, kdes)."""

import sympy as sp

from derivations.finding import DISCREPANCY, EXACT, Finding, is_zero, verdict_of


def equation_of_motion(S, k):
    """Eq. (seadyn) from Lagrange's equation with Rayleigh damping.

    T = J theta'^2/2, V = k theta^2/2, dissipation D theta'^2/2, generalised
    force tau_act: d/dt dT/dtheta' + dV/dtheta + dF/dtheta' = tau_act.

    Returns
    -------
    sympy.Expr
        Left side minus right side, in theta(t) and tau_act(t).
    """
    theta, tau = sp.Function("theta")(S.t), sp.Function("tau_act")(S.t)
    q, qd = sp.symbols("q qd")
    T = S.J_act * qd**2 / 2
    V = k * q**2 / 2
    F = S.D_act * qd**2 / 2
    on_path = {q: theta, qd: theta.diff(S.t)}
    lhs = sp.diff(sp.diff(T, qd).subs(on_path), S.t) + sp.diff(V, q).subs(on_path) + sp.diff(F, qd).subs(on_path)
    return lhs - tau


def transfer_function(S, k):
    """tau_hb(s)/tau_act(s) from eq. (seadyn) by Laplace transform, at rest."""
    theta, tau = sp.Function("theta"), sp.Function("tau_act")
    ode = S.J_act * theta(S.t).diff(S.t, 2) + S.D_act * theta(S.t).diff(S.t) + k * theta(S.t) - tau(S.t)
    L = sp.laplace_transform(ode, S.t, S.s, noconds=True)
    Theta, Tau = sp.symbols("Theta Tau")
    L = L.subs({sp.LaplaceTransform(theta(S.t), S.t, S.s): Theta, sp.LaplaceTransform(tau(S.t), S.t, S.s): Tau})
    L = L.subs({theta(0): 0, sp.Subs(sp.Derivative(theta(S.t), S.t), S.t, 0): 0})  # from rest
    Theta_s = sp.solve(L, Theta)[0]
    return sp.cancel(k * Theta_s / Tau)  # tau_hb = k theta, eq. (ksea)


def characteristic_frequencies(S, k):
    """Undamped natural, gain-peak and 0 dB frequencies of eq. (seatf) [rad/s].

    Returns
    -------
    (omega_n, omega_peak, omega_0dB) : sympy.Expr
        omega_n^2 = product of the poles; omega_peak where d|G|^2/d omega = 0;
        omega_0dB where |G| = 1 (both for light damping, D^2 < 2 k J).
    """
    w = S.omega
    poles = sp.solve(S.J_act * S.s**2 + S.D_act * S.s + k, S.s)
    omega_n = sp.sqrt(sp.cancel(poles[0] * poles[1]))
    mag2 = k**2 / ((k - S.J_act * w**2) ** 2 + (S.D_act * w) ** 2)
    peak = [x for x in sp.solve(sp.diff(1 / mag2, w), w) if x != 0]
    zero_db = [x for x in sp.solve(sp.numer(sp.together(1 / mag2 - 1)), w) if x != 0]
    return omega_n, peak[0], zero_db[0]


def findings(S):
    k, J, D = S.k_sea, S.J_act, S.D_act
    theta, tau = sp.Function("theta")(S.t), sp.Function("tau_act")(S.t)
    printed_dyn = J * theta.diff(S.t, 2) + D * theta.diff(S.t) + k * theta - tau
    dyn_ok = is_zero(equation_of_motion(S, k) - printed_dyn)
    printed_tf = k / (J * S.s**2 + D * S.s + k)
    tf_ok = is_zero(transfer_function(S, k) - printed_tf)

    omega_n, omega_peak, omega_0 = characteristic_frequencies(S, k)
    printed_wsat = sp.sqrt(k / S.J_sea)
    wsat_as_printed = is_zero(printed_wsat - omega_n)
    wsat_with_J_act = is_zero(printed_wsat.subs(S.J_sea, J) - omega_n)
    zeta = D / (2 * sp.sqrt(k * J))
    peak_ok = is_zero(omega_peak**2 - omega_n**2 * (1 - 2 * zeta**2))
    zero_db_ok = is_zero(omega_0**2 - 2 * omega_peak**2)

    tau_max, theta_max, w_sat = sp.symbols("tau_max theta_max omega_sat", positive=True)
    k_from_bandwidth = sp.solve(sp.Eq(w_sat, omega_n), k)[0]
    k_from_torque = tau_max / theta_max  # eq. (ksea) at the design point
    kdes_with_J_act = is_zero(k_from_bandwidth - w_sat**2 * J)
    theta_forced = sp.solve(sp.Eq(k_from_bandwidth, k_from_torque), theta_max)[0]

    return [
        Finding(
            "ksea",
            "linear spring law",
            r"\tau_{ls} = \tau_{hb} = k_{sea}\theta",
            r"\tau_{hb} = k_{sea}\theta",
            EXACT,
            "A definition (Hooke's law for a linear torsion spring); the human body is the fixed reference, so the spring torque is the output torque.",
        ),
        Finding(
            "seadyn",
            "actuator dynamics",
            r"J_{act}\ddot\theta + D_{act}\dot\theta + \tau_{hb} = \tau_{act}",
            sp.latex(sp.Eq(equation_of_motion(S, k) + tau, tau)),
            verdict_of(dyn_ok),
            "Lagrange's equation for T = J theta'^2/2, V = k theta^2/2 and Rayleigh dissipation D theta'^2/2 with generalised force tau_act.",
            checks=(("Lagrange's equation = printed eq. (seadyn)", dyn_ok),),
        ),
        Finding(
            "seatf",
            "transfer function of the linear SEA",
            r"\frac{\tau_{hb}(s)}{\tau_{act}(s)} = \frac{k_{sea}\theta(s)}{\tau_{act}(s)} = \frac{k_{sea}}{J_{act}s^2 + D_{act}s + k_{sea}}",
            sp.latex(transfer_function(S, k)),
            verdict_of(tf_ok),
            "SymPy's Laplace transform of eq. (seadyn) from rest, solved for Theta(s), times k_sea.",
            checks=(("Laplace route = printed eq. (seatf)", tf_ok),),
        ),
        Finding(
            "wsat",
            "saturation frequency",
            r"\omega_{sat} = \sqrt{\frac{k_{sea}}{J_{sea}}}",
            sp.latex(sp.Eq(sp.Symbol(r"\omega_n"), omega_n)),
            DISCREPANCY if wsat_with_J_act and not wsat_as_printed else verdict_of(wsat_as_printed),
            kind="notation",
            detail="J_sea is used but never defined; the only inertia of Fig. sea and eq. (seatf) is J_act, "
            "and with J_sea = J_act eq. (wsat) is the undamped natural frequency omega_n of eq. (seatf) "
            "(omega_n^2 = product of its poles). It is not where the gain 'begins to decrease': the gain "
            "peaks at omega_n sqrt(1 - 2 zeta^2), zeta = D/(2 sqrt(k J)), and crosses 0 dB at sqrt(2) times that.",
            corrected=r"\omega_{sat} = \sqrt{k_{sea}/J_{act}}",
            checks=(
                ("printed form with J_sea = J_act equals omega_n", wsat_with_J_act),
                ("gain peak at omega_n^2 (1 - 2 zeta^2)", peak_ok),
                ("0 dB crossing at sqrt(2) x gain peak", zero_db_ok),
            ),
        ),
        Finding(
            "kdes",
            "stiffness from torque and bandwidth requirements",
            r"k_{sea} = \omega_{sat}^2 J_{sea} = \frac{\tau_{max}}{\theta_{max}}",
            sp.latex(sp.Eq(k_from_bandwidth, k_from_torque)),
            DISCREPANCY if kdes_with_J_act else EXACT,
            kind="notation",
            detail="As in eq. (wsat), J_sea must read J_act. Each equality follows (eq. wsat solved for k; "
            "eq. ksea at the design point), but together they over-determine k_sea: tau_max, theta_max and "
            "omega_sat cannot be chosen independently, the maximum deflection is then forced to "
            f"theta_max = {sp.sstr(theta_forced)}.",
            corrected=r"k_{sea} = \omega_{sat}^2 J_{act} = \frac{\tau_{max}}{\theta_{max}},\quad \theta_{max} = \frac{\tau_{max}}{J_{act}\,\omega_{sat}^2}",
            checks=(("k from eq. (wsat) = omega_sat^2 J_act", kdes_with_J_act),),
        ),
    ]
