"""Inverse design of the NSEE from torque and bandwidth requirements.

Beyond the paper: it sizes the NSEE for "more than 15 Hz at +-15 Nm" by the
secant stiffness (Sec. IV-A); here a design is sized by its steady-state
bandwidth. Run ``python -m pipeline.tools.inverse_design --help``.

Requirements: a torque amplitude range [tau_min, tau_max], one or more
targets "A_tau:f" (the guaranteed 0 dB bandwidth at A_tau at least f Hz), a
largest static deflection at tau_max, and bounds on n, k_s, R, r (or a
catalogue of spring rates). J_act, D_act and the experiment settings come
from a base params file.

Bandwidth model: the guaranteed bandwidth of the first-harmonic balance of
the exact law's DF (pipeline.solvers.first_harmonic.bandwidths): below it every
stable steady state transmits at least the input amplitude, whatever the
history (results/nfr.md; within 0.04 Hz of the harmonic balance of the exact
model for the paper's actuator).

The drive: where the base params file has a [motor] table, a design must
also be one its drive can hold at each target, open loop: the target's
torque within the peak and the continuous torque, and at the target
frequency the speed of the largest stable steady state of the DF balance
(the one a slow sweep up reaches) within the speed limit (on a torque-speed
line, |tau / stall + theta' / no_load| <= 1 over the cycle, the phasors
of the balance). A stiffer element deflects less, so the speed limit is a
lower bound on K like the bandwidth. Like the bandwidth it is the DF
balance's, not the exact model's: check a design with ``make all``
(results/deliverable_torque.csv, results/datasheet.md).

Objective (ranked, lowest first): compliance, the DF stiffness N_tau at
tau_min of the exact law [N m/rad]: the softest element that meets the
requirements protects the user best at small torques.

Method: n and k_s enter the torque only as K = n k_s, and for fixed bars
(R, r) the torque, the bandwidths and the objective all grow with K. So for
each (R, r) the best K is the smallest feasible one, found by bisection
(the deflection bound gives it in closed form); (R, r) is then searched on a
grid and polished by scipy.optimize.minimize (Nelder-Mead, bounded). The
search uses eq. (df)'s closed form, the final K of each candidate is
re-bisected with the exact law's DF. Each n in its bounds then gets
k_s = K / n (or the next catalogue rate up, which keeps feasibility).
"""

import argparse
import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from pipeline.model.describing_function import amplitude_from_torque, describing_function, df_law
from pipeline.model.elastic_element import NSEE
from pipeline.model.params import MM, N_PER_MM, ParamsError, load, parse
from pipeline.solvers import first_harmonic

K_RTOL = 1e-4  # bisection on K, relative
SEARCH_POINTS = 151  # phase samples that bracket the folds during the search
DISTINCT_M = 1e-4  # designs whose bars differ by less than this [m] are one


@dataclass(frozen=True)
class Requirements:
    tau_min: float
    tau_max: float
    targets: tuple  # ((A_tau [N m], f [Hz]), ...)
    theta_max: float  # [rad]
    n: tuple  # (lo, hi) springs
    k_s: tuple  # (lo, hi) [N/m]
    R: tuple  # (lo, hi) [m]
    r: tuple  # (lo, hi) [m]
    catalogue: tuple = ()  # spring rates [N/m], or empty
    motor: object = None  # pipeline.model.motor.Motor of the base file, or None (unlimited)


@dataclass(frozen=True)
class Design:
    n_springs: int
    k_s: float  # [N/m]
    R: float  # [m]
    r: float  # [m]
    compliance: float  # N_tau at tau_min [N m/rad]
    bandwidth_hz: tuple  # guaranteed bandwidth at each target [Hz]
    deflection: float  # static deflection at tau_max [rad]

    @property
    def nsee(self):
        return NSEE(self.n_springs, self.k_s, self.R, self.r)


def _unit(R, r):
    return NSEE(1, 1.0, R, r)  # torque per unit K = n k_s


def _meets(K, R, r, req, J, D, law_name, points):
    nsee = NSEE(1, K, R, r)
    law = df_law(nsee, law_name)
    for a, f in req.targets:
        if a >= nsee.max_static_torque:
            return False
        g, _ = first_harmonic.bandwidths(law, J, D, a, points)
        if not g >= 2 * np.pi * f:  # NaN fails too
            return False
        if req.motor is not None and not drive_holds(law, J, D, a, 2 * np.pi * f, req.motor):
            return False
    return True


def drive_holds(law, J, D, A_tau, omega, motor):
    """Whether ``motor``'s speed limit holds the DF balance's largest stable steady state at (A_tau, omega).

    theta = A sin(omega t - phi) on the branch a slow sweep up is on
    (first_harmonic.point_at_frequency, ``"low"``); its speed omega A, and on a
    torque-speed line the largest |tau / stall + theta' / no_load| over the
    cycle, |A_tau / stall + i omega A e^{-i phi} / no_load|. The torque limits
    do not depend on the design (``torque_within``).
    """
    try:
        A, phi = first_harmonic.point_at_frequency(law, J, D, A_tau, omega, branch="low")
    except ValueError:
        return False  # no steady state there within the static range
    if motor.max_speed is not None:
        return omega * A <= motor.max_speed
    return abs(A_tau / motor.stall_torque + 1j * omega * A * np.exp(-1j * phi) / motor.no_load_speed) <= 1.0


def torque_within(req):
    """The first target whose torque the drive cannot apply, as a sentence; None if every one is within."""
    m = req.motor
    for a, f in req.targets:
        if a > m.peak_torque:
            return f"--target {a:g}:{f:g} needs {a:g} N m, above the drive's peak torque motor.peak_torque_Nm = {m.peak_torque:g}"
        if a / np.sqrt(2) > m.continuous_torque:
            return f"--target {a:g}:{f:g} needs {a / np.sqrt(2):.4g} N m RMS, above the drive's continuous torque motor.continuous_torque_Nm = {m.continuous_torque:g}"
    return None


def smallest_scale(R, r, req, J, D, law_name="maclaurin", bracket=None, points=SEARCH_POINTS):
    """The smallest K = n k_s [N/m] meeting every requirement for bars R, r."""
    unit = _unit(R, r)
    theta_cap = min(req.theta_max, unit.peak_deflection)
    K_static = req.tau_max / float(unit.torque(theta_cap)) * (1 + 1e-9)  # tau_max reached within theta_max
    lo, hi = bracket if bracket else (K_static, 2 * K_static)
    lo = max(lo, K_static)
    if _meets(lo, R, r, req, J, D, law_name, points):
        return lo
    while not _meets(hi, R, r, req, J, D, law_name, points):
        lo, hi = hi, 2 * hi
        if hi > 1e4 * K_static:
            return np.inf
    while hi - lo > K_RTOL * hi:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if _meets(mid, R, r, req, J, D, law_name, points) else (mid, hi)
    return hi


def compliance(nsee, tau_min):
    """N_tau [N m/rad] of the exact law at the static deflection of tau_min."""
    A = amplitude_from_torque(nsee.law("exact"), np.array([tau_min]))
    return float(describing_function(nsee, A, "exact")[0])


def _objective(x, req, J, D):
    R, r = x
    if not (req.R[0] <= R <= req.R[1] and req.r[0] <= r <= req.r[1] and r < R):
        return np.inf
    K = smallest_scale(R, r, req, J, D)
    k_lo, k_hi = (min(req.catalogue), max(req.catalogue)) if req.catalogue else req.k_s
    if not K <= req.n[1] * k_hi:  # needs more spring than the bounds allow
        return np.inf
    return compliance(NSEE(1, max(K, req.n[0] * k_lo), R, r), req.tau_min)


def search(req, J, D, grid=5, keep=3):
    """Ranked designs meeting ``req``, best first (possibly empty)."""
    Rs, rs = np.linspace(*req.R, grid), np.linspace(*req.r, grid)
    starts = sorted(((_objective((R, r), req, J, D), R, r) for R in Rs for r in rs if r < R), key=lambda t: t[0])
    found = []
    for value, R, r in starts[:keep]:
        if not np.isfinite(value):
            continue
        span = [(req.R[1] - req.R[0]) / grid, (req.r[1] - req.r[0]) / grid]
        simplex = np.array([[R, r], [R - span[0] / 2, r], [R, r - span[1] / 2]])
        res = minimize(
            _objective,
            [R, r],
            args=(req, J, D),
            method="Nelder-Mead",
            bounds=[req.R, req.r],
            options=dict(initial_simplex=simplex, xatol=1e-4, fatol=1e-6, maxfev=60),
        )
        R_o, r_o = res.x if np.isfinite(res.fun) and res.fun <= value else (R, r)
        K_mac = smallest_scale(R_o, r_o, req, J, D)
        K = smallest_scale(R_o, r_o, req, J, D, "exact", bracket=(0.8 * K_mac, 1.25 * K_mac), points=401)
        found += _springs(K, R_o, r_o, req, J, D)
    found.sort(key=lambda d: (d.compliance, d.n_springs))
    unique = []
    for d in found:
        if not any(
            abs(d.R - u.R) < DISTINCT_M and abs(d.r - u.r) < DISTINCT_M and d.n_springs == u.n_springs for u in unique
        ):
            unique.append(d)
    return unique


def _springs(K, R, r, req, J, D):
    out = []
    for n in range(req.n[0], req.n[1] + 1):
        k = K / n  # a stiffer spring stays feasible: round up into the bounds or the catalogue
        if req.catalogue:
            fits = [c for c in sorted(req.catalogue) if c >= k * (1 - 1e-12)]
            if not fits:
                continue
            k = fits[0]
        elif k > req.k_s[1]:
            continue
        k = max(k, req.k_s[0]) if not req.catalogue else k
        nsee = NSEE(n, k, R, r)
        law = df_law(nsee, "exact")
        bw = tuple(first_harmonic.bandwidths(law, J, D, a)[0] / (2 * np.pi) for a, _ in req.targets)
        theta = float(amplitude_from_torque(nsee.law("exact"), np.array([req.tau_max]))[0])
        out.append(Design(n, k, R, r, compliance(nsee, req.tau_min), bw, theta))
    return out


def params_text(base_text, design):
    """The base params file with its [nsee] values replaced by the design's."""
    values = {
        "n_springs": str(int(design.n_springs)),
        "k_s_N_per_mm": repr(float(design.k_s / N_PER_MM)),
        "R_mm": repr(float(design.R / MM)),
        "r_mm": repr(float(design.r / MM)),
    }
    text = base_text
    for key, value in values.items():
        text, count = re.subn(rf"(?m)^({key}\s*=\s*)[^#\n]*?(\s*(#.*)?)$", rf"\g<1>{value}\g<2>", text)
        if count != 1:
            raise ParamsError(f"base params file has {count} '{key}' lines, expected 1")
    return text


def _range(text, name, scale=1.0, integer=False):
    try:
        lo, hi = (int(x) if integer else float(x) * scale for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--{name} = {text!r} must be LO:HI") from None
    if not 0 < lo <= hi:
        raise argparse.ArgumentTypeError(f"--{name} = {text!r} needs 0 < LO <= HI")
    return lo, hi


def _parser():
    p = argparse.ArgumentParser(
        prog="python -m pipeline.tools.inverse_design",
        description="Find NSEE designs (n, k_s, R, r) that meet a torque range, guaranteed 0 dB bandwidths "
        "(first-harmonic balance of the exact law's DF) and a deflection limit, ranked by compliance "
        "(the DF stiffness at the smallest torque, lowest first). Where the base params file has a [motor] table, "
        "a design is feasible only if that drive can hold each target open loop: its torque within the peak and "
        "continuous torque, and the steady state's speed at the target frequency within the speed limit. "
        "The best is written as a params file that `make all PARAMS=... OUT=...` takes as it is.",
        epilog="example: python -m pipeline.tools.inverse_design params/paper.toml --torque 1:15 --target 15:15 --max-deflection-rad 0.35 --n 2:6 --k-s 5:60 --R 50:90 --r 20:60 --out my_nsea.toml",
    )
    p.add_argument(
        "base", help="params file giving J_act, D_act, the experiment settings and, if it has one, the drive ([motor])"
    )
    p.add_argument("--torque", required=True, metavar="MIN:MAX", help="torque amplitude range [N m]")
    p.add_argument(
        "--target",
        required=True,
        action="append",
        metavar="A_TAU:F",
        help="guaranteed bandwidth of at least F [Hz] at torque amplitude A_TAU [N m]; repeatable",
    )
    p.add_argument(
        "--max-deflection-rad", required=True, type=float, help="largest static deflection at the largest torque [rad]"
    )
    p.add_argument("--n", default="1:8", metavar="LO:HI", help="number of springs (default 1:8)")
    p.add_argument("--k-s", default="1:200", metavar="LO:HI", help="spring rate [N/mm] (default 1:200)")
    p.add_argument("--R", default="20:150", metavar="LO:HI", help="long bar [mm] (default 20:150)")
    p.add_argument("--r", default="10:140", metavar="LO:HI", help="short bar [mm] (default 10:140)")
    p.add_argument("--catalogue", metavar="K1,K2,...", help="available spring rates [N/mm]; overrides --k-s")
    p.add_argument("--grid", type=int, default=5, help="grid points per bar length before polishing (default 5)")
    p.add_argument("--starts", type=int, default=3, help="best grid points polished by Nelder-Mead (default 3)")
    p.add_argument("--top", type=int, default=5, help="designs to list (default 5)")
    p.add_argument("--out", help="write the best design here as a params file")
    return p


def requirements(args):
    """Requirements from parsed arguments; ValueError names the bad one."""
    tau = _range(args.torque, "torque")
    targets = []
    for t in args.target:
        try:
            a, f = (float(x) for x in t.split(":"))
        except ValueError:
            raise ValueError(f"--target = {t!r} must be A_TAU:F") from None
        if not (a > 0 and f > 0):
            raise ValueError(f"--target = {t!r} needs A_TAU > 0 and F > 0")
        targets.append((a, f))
    if not args.max_deflection_rad > 0:
        raise ValueError(f"--max-deflection-rad = {args.max_deflection_rad!r} must be > 0")
    catalogue = ()
    if args.catalogue:
        try:
            catalogue = tuple(float(x) * N_PER_MM for x in args.catalogue.split(","))
        except ValueError:
            raise ValueError(f"--catalogue = {args.catalogue!r} must be comma-separated numbers") from None
        if not all(c > 0 for c in catalogue):
            raise ValueError(f"--catalogue = {args.catalogue!r} must be positive")
    return Requirements(
        tau_min=tau[0],
        tau_max=tau[1],
        targets=tuple(targets),
        theta_max=args.max_deflection_rad,
        n=_range(args.n, "n", integer=True),
        k_s=_range(args.k_s, "k-s", N_PER_MM),
        R=_range(args.R, "R", MM),
        r=_range(args.r, "r", MM),
        catalogue=catalogue,
    )


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        req = requirements(args)
        base_text = Path(args.base).read_text(encoding="utf-8")
        base = load(args.base)
    except (ValueError, argparse.ArgumentTypeError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    J, D = base.actuator.J_act, base.actuator.D_act
    req = replace(req, motor=base.motor)
    if req.motor is not None and torque_within(req) is not None:
        print(f"no design meets the requirements: {torque_within(req)} ({args.base})", file=sys.stderr)
        return 1
    designs = search(req, J, D, grid=args.grid, keep=args.starts)
    if not designs:
        print("no design meets the requirements within the bounds", file=sys.stderr)
        return 1
    print(
        f"{'rank':>4} {'n':>3} {'k_s [N/mm]':>11} {'R [mm]':>8} {'r [mm]':>8} {'N_tau(tau_min) [N m/rad]':>25} {'theta(tau_max) [rad]':>21}  guaranteed bandwidth [Hz]"
    )
    for i, d in enumerate(designs[: args.top], 1):
        bw = ", ".join(f"{b:.2f} at {a:g} N m" for b, (a, _) in zip(d.bandwidth_hz, req.targets))
        print(
            f"{i:>4} {d.n_springs:>3} {d.k_s / N_PER_MM:>11.4f} {d.R / MM:>8.3f} {d.r / MM:>8.3f} {d.compliance:>25.4f} {d.deflection:>21.4f}  {bw}"
        )
    if args.out:
        text = params_text(base_text, designs[0])
        parse(text, source=args.out)  # the file it writes is a valid params file
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
