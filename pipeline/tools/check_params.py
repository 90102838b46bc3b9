"""``python -m pipeline.tools.check_params FILE``: check a params file and advise on its range.

Prints the file in SI with the derived alpha, beta and torque peak, the
frequencies that matter at the smallest and the largest torque amplitude
(the first-harmonic balance of the exact law's DF: its folds, its 0 dB
point, where it reaches the torque-peak deflection), and the build's
worst-case cost against its budget. A frequency outside the sweep range is
warned about on stderr, with the key to change; the exit status is still
0. A bad file exits 2 with one line, as every stage does.

Kept apart from pipeline/model/params.py so that the stages, which load
params through it, do not depend on the balance that this advice uses.
"""

import argparse
import sys

import numpy as np

from pipeline.model import budget, describing_function
from pipeline.model.params import all_sweep_frequencies_hz, load_or_exit, sweep_frequencies_hz
from pipeline.solvers import first_harmonic


def frequencies_that_matter(params, amplitude_Nm):
    """{name: frequency [Hz]} of the exact law's DF balance at one amplitude.

    Names: "jump-down fold" and "jump-up fold" (the fold of highest gain
    and the next one), "0 dB point" (where the first-harmonic gain is 1), and
    "torque peak" (the lowest frequency where the balance reaches the
    torque-peak deflection). Absent where the balance has none.
    """
    J, D = params.actuator.J_act, params.actuator.D_act
    law = describing_function.df_law(params.nsee, "exact")
    _, folds, limits = first_harmonic.response_curve(law, J, D, amplitude_Nm)
    out = {}
    down = [f for f in folds if f.kind == "jump_down"]
    if down:
        top = max(down, key=lambda f: f.gain)
        out["jump-down fold"] = top.omega / (2 * np.pi)
        after = [f for f in folds if f.phi > top.phi]
        if after and after[0].kind == "jump_up":
            out["jump-up fold"] = after[0].omega / (2 * np.pi)
    point = first_harmonic.zero_db_point(law, J, D, amplitude_Nm)
    if point is not None:
        out["0 dB point"] = point[2] / (2 * np.pi)
    if limits:
        out["torque peak"] = min(x.omega for x in limits) / (2 * np.pi)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m pipeline.tools.check_params", description=__doc__.split("\n\n")[0])
    parser.add_argument("params", help="params file (TOML, Table I's units)")
    args = parser.parse_args(argv)
    p = load_or_exit(args.params)
    n, exp = p.nsee, p.experiment
    print(f"{p.source}: valid")
    print(f"  J_act = {p.actuator.J_act!r} kg m^2, D_act = {p.actuator.D_act!r} N m s/rad")
    print(f"  n = {n.n_springs}, k_s = {n.k_s!r} N/m, R = {n.R!r} m, r = {n.r!r} m")
    print(f"  alpha = {n.alpha!r} rad^2, beta = {n.beta!r} m^2, n k_s beta = {n.torque_scale!r} N m")
    print(f"  torque peak {n.max_static_torque!r} N m at {n.peak_deflection!r} rad")
    f_min, f_max = exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz
    print(f"  frequencies that matter (DF balance of the exact law; sweep range {f_min:g}-{f_max:g} Hz):")
    warnings = []
    for a in sorted({exp.torque_amplitudes_Nm[0], exp.torque_amplitudes_Nm[-1]}):
        found = frequencies_that_matter(p, a)
        cells = ", ".join(f"{k} {v:.4g} Hz" for k, v in found.items()) or "no fold, no 0 dB point"
        print(f"    +-{a:g} N m: {cells}")
        for k, v in found.items():
            if k == "torque peak":
                if v <= f_max:
                    warnings.append(
                        f"at +-{a:g} N m the steady state reaches the torque-peak deflection at {v:.4g} Hz, inside the sweep range: the resonance leaves the NSEE's static range"
                    )
            elif v > f_max:
                warnings.append(
                    f"at +-{a:g} N m the {k}, {v:.4g} Hz, lies above the sweep range: raise experiment.sweep_freq_max_Hz to at least {np.ceil(1.1 * v):g}"
                )
            elif v < f_min:
                warnings.append(
                    f"at +-{a:g} N m the {k}, {v:.4g} Hz, lies below the sweep range: lower experiment.sweep_freq_min_Hz"
                )
    costs = budget.costs(
        n,
        p.actuator.J_act,
        exp,
        all_sweep_frequencies_hz(exp)[0],
        sweep_frequencies_hz(exp, exp.stepped_sweep_step_Hz),
        p.continuation,
    )
    print(
        "  worst-case build cost (share of its budget): "
        + ", ".join(f"{k} {v:.3g} ({100 * v / budget.BUDGETS[k]:.0f} %)" for k, v in costs.items())
    )
    print(
        f"  continuation: at most {p.continuation.max_families_per_amplitude} orbit families per amplitude and kind of bifurcation (continuation.max_families_per_amplitude)"
    )
    m = p.motor
    if m is None:
        print("  motor: none ([motor] table absent): the drive is unlimited, and the results say what it must deliver")
    else:
        speed = (
            f"maximum speed {m.max_speed:.4g} rad/s"
            if m.max_speed is not None
            else f"torque-speed line {m.stall_torque:g} N m at stall to {m.no_load_speed:.4g} rad/s at no load"
        )
        print(f"  motor: peak {m.peak_torque:g} N m, continuous {m.continuous_torque:g} N m, {speed}")
        above = [a for a in p.experiment.torque_amplitudes_Nm if a > m.peak_torque]
        if above:
            warnings.append(
                f"experiment.torque_amplitudes_Nm has {above[0]!r} N m, above motor.peak_torque_Nm = {m.peak_torque!r}: the open-loop results there assume a stronger drive"
            )
    for w in warnings:
        print(f"warning: {p.source}: {w}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
