"""Stage: the actuator's one-page datasheet, in numbers (beyond the paper).

What a designer pins beside the bench, per torque amplitude A_tau of the
params file: the guaranteed and best-case steady-state 0 dB bandwidth of
the exact model (results/bandwidth.csv) and its hysteresis band
(results/folds.csv); and at the guaranteed bandwidth, what the drive must
deliver open loop to hold it: the stable steady states at (A_tau, f) are
found on the amplitude arc (pipeline.solvers.deliverable_torque), and the
largest of their needs is reported (peak and RMS torque, peak speed, peak
mechanical power, pipeline.model.motor.needs), with the spring's largest
stored energy over the cycle. With a [motor] table, whether the drive has
it (``within``, or the first limit it breaks). ``datasheet.md`` adds the
spring's range and the deliverable torque of results/deliverable_torque.csv.

Writes ``datasheet.csv`` and ``datasheet.md``.
"""

from dataclasses import replace

import numpy as np

from pipeline.build import markdown, stage
from pipeline.model import motor as motor_mod
from pipeline.model.describing_function import df_law
from pipeline.solvers import deliverable_torque as dt
from pipeline.solvers.harmonic_balance import solve_fixed_frequency, time_samples

WRITES = {
    "datasheet.csv": "beyond the paper: per torque amplitude `amplitude_Nm`, the exact model's guaranteed and best-case steady-state 0 dB bandwidth (`guaranteed_Hz`, `best_case_Hz`, with their statuses, from bandwidth.csv) and hysteresis band (`jump_up_Hz`, `jump_down_Hz`, with their statuses, from folds.csv), and at the guaranteed bandwidth the largest over the stable steady states there of what the drive must deliver (`peak_torque_Nm`, `rms_torque_Nm`, `peak_speed_rad_s`, `peak_power_W`) and of the stored energy `stored_energy_J`, with `states` (stable steady states found there), `drive` (`unlimited`, `within`, or the limits of the [motor] table it breaks, joined by `+`, the most broken first) and `status` (`ok`, or why there is no row's numbers: `no_bandwidth`, `no_stable_state`)",
    "datasheet.md": "beyond the paper: the datasheet in words and tables: the actuator, the drive, the spring's range, the bandwidths with what they need, and the deliverable torque",
}
READS = ("bandwidth.csv", "folds.csv", "deliverable_torque.csv")

DELIVERABLE_ROWS = 8  # frequencies of results/deliverable_torque.csv the Markdown shows, evenly over the range


def build(params, results):
    bw, folds, deliverable = stage.read_inputs(results, "bandwidth.csv", "folds.csv", "deliverable_torque.csv")
    hb, fh = bw["method"] == "multiharmonic", folds["method"] == "multiharmonic"
    amps = bw["amplitude_Nm"][hb]
    rows = [
        bandwidth_row(params, a, g, b, s)
        for a, g, b, s in zip(amps, bw["guaranteed_Hz"][hb], bw["best_case_Hz"][hb], bw["guaranteed_status"][hb])
    ]
    columns = {key: np.array([row[key] for row in rows]) for key in rows[0]}
    columns["guaranteed_status"], columns["best_case_status"] = bw["guaranteed_status"][hb], bw["best_case_status"][hb]
    jumps = {float(a): i for i, a in enumerate(folds["amplitude_Nm"][fh])}
    for side in ("jump_up", "jump_down"):
        at = [jumps.get(float(a)) for a in amps]
        hz, status = folds[f"{side}_Hz"][fh], folds[f"{side}_status"][fh]
        columns[f"{side}_Hz"] = np.array([hz[i] if i is not None else np.nan for i in at])
        columns[f"{side}_status"] = np.array([status[i] if i is not None else "not_computed" for i in at])
    return {
        "datasheet.csv": stage.csv_text(columns),
        "datasheet.md": _markdown(params, columns, deliverable),
    }


def bandwidth_row(params, amplitude, guaranteed_hz, best_hz, status):
    """datasheet.csv's row at one amplitude: at the guaranteed bandwidth, the largest needs of the stable states there."""
    nsee, J, D, motor = params.nsee, params.actuator.J_act, params.actuator.D_act, params.motor
    row = {"amplitude_Nm": float(amplitude), "guaranteed_Hz": float(guaranteed_hz), "best_case_Hz": float(best_hz)}
    empty = dict.fromkeys((*motor_mod.NEEDS, "stored_energy_J"), np.nan)
    if status != "found":
        return (
            row | empty | {"states": 0, "drive": "unlimited" if motor is None else "unknown", "status": "no_bandwidth"}
        )
    omega = 2 * np.pi * guaranteed_hz
    arc = dt.amplitude_arc(nsee, J, D, omega, float(amplitude), nsee.peak_deflection, df_law(nsee, "exact"))
    # the stable states at the input: each piece's end at the cap, solved at exactly A_tau
    ends = np.flatnonzero(arc.stable & np.isclose(arc.A_tau, amplitude, rtol=1e-6))
    p = dt.problem(nsee, J, D, float(amplitude), arc.harmonics, omega)
    X = []
    for i in ends:
        try:
            X.append(solve_fixed_frequency(p, arc.X[i], omega))
        except (RuntimeError, np.linalg.LinAlgError):
            continue
    if not X:
        return (
            row
            | empty
            | {"states": 0, "drive": "unlimited" if motor is None else "unknown", "status": "no_stable_state"}
        )
    at_input = replace(arc, A_tau=np.full(len(X), float(amplitude)), X=np.array(X))
    tau_act, speed, _ = dt.orbit_samples(nsee, J, D, at_input)
    needs = {key: float(np.max(value)) for key, value in motor_mod.needs(tau_act, speed).items()}
    theta = time_samples(p, at_input.X, 2 * dt.MEASURE_SAMPLES * arc.harmonics)
    energy = float(np.max(nsee.potential_energy(np.max(np.abs(theta), axis=1))))
    if motor is None:
        drive = "unlimited"
    else:
        use = np.max(motor.usage(tau_act, speed), axis=0)
        broken = [name for name, u in sorted(zip(motor_mod.LIMITS, use), key=lambda nu: -nu[1]) if u > 1.0 + 1e-9]
        drive = "+".join(broken) if broken else "within"  # the limits it breaks, the most broken first
    return row | needs | {"stored_energy_J": energy, "states": len(X), "drive": drive, "status": "ok"}


def _markdown(params, c, deliverable):
    nsee, motor, exp = params.nsee, params.motor, params.experiment
    lines = [
        "# Datasheet",
        "",
        f"Actuator of `{params.source}`: J_act = {params.actuator.J_act:g} kg m^2, D_act = {params.actuator.D_act:g} N m s/rad; "
        f"NSEE of {nsee.n_springs} springs of {nsee.k_s / 1e3:g} N/mm on bars R = {nsee.R * 1e3:g} mm, r = {nsee.r * 1e3:g} mm.",
        "",
        f"The spring's static range: up to {nsee.max_static_torque:.4g} N m at {nsee.peak_deflection:.4g} rad (the torque peak); "
        f"stiffness {float(nsee.stiffness(np.zeros(1))[0]):.4g} N m/rad at rest. Figure: paper_figs/datasheet.pdf.",
        "",
    ]
    if motor is None:
        lines += [
            "Drive: none given (no [motor] table), so none is assumed: every number below says what a drive must deliver.",
            "",
        ]
    else:
        speed = (
            f"maximum speed {motor.max_speed:.4g} rad/s"
            if motor.max_speed is not None
            else f"torque-speed line from {motor.stall_torque:g} N m at stall to {motor.no_load_speed:.4g} rad/s at no load"
        )
        lines += [
            f"Drive ([motor] table, at the actuator side): peak {motor.peak_torque:g} N m, continuous {motor.continuous_torque:g} N m, {speed}.",
            "",
        ]
        above = [a for a in exp.torque_amplitudes_Nm if a > motor.peak_torque]
        if above:
            lines += [
                f"The experiment's inputs of {', '.join(f'{a:g}' for a in above)} N m are above the drive's peak torque: the open-loop results at them assume a stronger drive.",
                "",
            ]
    lines += [
        "## 0 dB bandwidth and what holding it takes",
        "",
        "Exact model, steady state (results/bandwidth.csv, folds.csv); at the guaranteed bandwidth, the most any stable steady state there needs from the drive, open loop.",
        "",
        *markdown.table(
            [
                "A_tau [N m]",
                "guaranteed [Hz]",
                "best case [Hz]",
                "hysteresis [Hz]",
                "peak torque [N m]",
                "RMS torque [N m]",
                "peak speed [rad/s]",
                "peak power [W]",
                "stored energy [J]",
                "drive",
            ],
            [
                [
                    f"{a:g}",
                    markdown.fixed(g, 2),
                    markdown.fixed(b, 2),
                    (f"{markdown.fixed(u, 2)}-{markdown.fixed(d, 2)}" if np.isfinite(u) and np.isfinite(d) else "-"),
                    markdown.fixed(pt, 1),
                    markdown.fixed(rt, 1),
                    markdown.fixed(sp, 1),
                    markdown.fixed(pw, 0),
                    markdown.fixed(e, 3),
                    dr if st == "ok" else st,
                ]
                for a, g, b, u, d, pt, rt, sp, pw, e, dr, st in zip(
                    c["amplitude_Nm"],
                    c["guaranteed_Hz"],
                    c["best_case_Hz"],
                    c["jump_up_Hz"],
                    c["jump_down_Hz"],
                    c["peak_torque_Nm"],
                    c["rms_torque_Nm"],
                    c["peak_speed_rad_s"],
                    c["peak_power_W"],
                    c["stored_energy_J"],
                    c["drive"],
                    c["status"],
                )
            ],
        ),
        "",
    ]
    lines += _deliverable_section(deliverable, motor)
    return "\n".join(lines)


def _deliverable_section(d, motor):
    n = d["freq_Hz"].size
    pick = np.unique(np.round(np.linspace(0, n - 1, min(DELIVERABLE_ROWS, n))).astype(int))
    cap = "the drive's limits" if motor is not None else f"inputs up to {d['input_max_Nm'][0]:g} N m (no drive given)"
    lines = [
        "## Deliverable output torque, open loop",
        "",
        f"The largest steady peak output torque within {cap} (results/deliverable_torque.csv, every frequency there): "
        "guaranteed where every stable steady state at the input is within them (the least counted), best case on any; "
        "beside them the linear spring of eq. (kdes) under the same limits. `limit` names what keeps each from going higher (docs/motor.md).",
        "",
        *markdown.table(
            ["f [Hz]", "guaranteed [N m]", "limit", "best case [N m]", "limit", "linear spring [N m]", "status"],
            [
                [
                    f"{d['freq_Hz'][i]:g}",
                    _torque(d["guaranteed_Nm"][i]),
                    str(d["guaranteed_limit"][i]),
                    _torque(d["best_case_Nm"][i]),
                    str(d["best_case_limit"][i]),
                    _torque(d["linear_Nm"][i]),
                    str(d["status"][i]),
                ]
                for i in pick
            ],
        ),
        "",
    ]
    short = d["status"] != "ok"
    if short.any():
        lines += [
            f"At {int(short.sum())} of {n} frequencies the arc is incomplete or its residual above tolerance (`status`); their figures are bounds from what was found.",
            "",
        ]
    return lines


def _torque(x):
    """A torque [N m] to three significant digits ("-" where none): the chart spans decades."""
    return f"{x:.3g}" if np.isfinite(x) else "-"


if __name__ == "__main__":
    stage.main(build)
