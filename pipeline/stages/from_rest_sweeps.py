"""Stage: frequency responses of both models (Figs. fa_phs, fa_dfs).

Every torque amplitude of the params file, on every sweep grid (one per
step of ``sweep_freq_steps_Hz``), from rest, with both gain definitions:
eq. (gain) over [T, 2T] (``gain_eq_dB``) and over the settled steady state
(``gain_steady_dB``, with ``settled`` and its period in input periods,
``steady_periods``), the largest steady deflection ``deflection_max_rad``
and the case's ``status`` (pipeline.solvers.simulate.CASE_STATUSES: settled,
subharmonic, unsettled, or beyond the NSEE's torque peak). The DF model is run for every DF stiffness and
inversion of pipeline.model.describing_function (the paper's is df_maclaurin with the
maclaurin inversion). All cases are one batch of pipeline.solvers.simulate;
frequencies shared by several grids are simulated once. A physical case
near a period-one steady state solves for it by Newton on the period map
rather than waiting (pipeline.solvers.simulate's ``shoot``): the steady state the
run was closing in on, reached where waiting would have taken longer than
``settle_max_time_s``.

Writes ``fa_phs.csv`` and ``fa_dfs.csv``.
"""

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import df_stiffness
from pipeline.model.params import all_sweep_frequencies_hz
from pipeline.model.result_names import DF_STIFFNESS, INVERSIONS
from pipeline.solvers.simulate import case_status, simulate

WRITES = {
    (
        "fa_phs.csv",
        "fa_dfs.csv",
    ): "frequency responses from rest, per grid, amplitude and frequency: `gain_eq_dB` (eq. (21) over [T, 2T]), `gain_steady_dB` (over the settled steady state), `settled`, `steady_periods` (1 = at the input period, 2-4 = subharmonic), `periods` simulated from rest, `shooting_periods` (periods integrated by the Newton steps that solve for a period-one steady state once the run nears one, pipeline.solvers.simulate's shoot; 0 for the DF model, solved in closed form), `deflection_max_rad` (over the steady state) and `status` (`settled`, `subharmonic`, `unsettled`, `drifting`: the gain repeats but the mean deflection still moves, a transient offset the NSEE restores only slowly, or `beyond_torque_peak`: the deflection passes the NSEE's torque-peak deflection); the DF file once per DF stiffness (`df_maclaurin` = eq. (20), `df_exact` = numerical DF of eq. (8), `secant` = tau(A)/A) and inversion (`maclaurin` = eq. (22), `exact`)",
}
READS = ()


def variants():
    """(model, stiffness, inversion) of every swept model, physical first."""
    return [("physical", "exact_law", "none")] + [
        ("describing_function", s, i) for s in DF_STIFFNESS for i in INVERSIONS
    ]


def run_sweep(params):
    """Simulate every (variant, amplitude, frequency); return per-variant results."""
    exp, nsee = params.experiment, params.nsee
    amps = np.array(exp.torque_amplitudes_Nm)
    freqs, members = all_sweep_frequencies_hz(exp)
    A_tau = np.repeat(amps, freqs.size)
    F = np.tile(freqs, amps.size)
    blocks, N_all = [], []
    for model, stiffness, inversion in variants():
        N = np.full(amps.size, np.nan) if model == "physical" else df_stiffness(nsee, amps, stiffness, inversion)
        N_all.append(np.repeat(N, freqs.size))
        blocks.append((model, stiffness, inversion))
    n = A_tau.size
    res = simulate(
        nsee,
        params.actuator,
        np.tile(A_tau, len(blocks)),
        2 * np.pi * np.tile(F, len(blocks)),
        np.concatenate(N_all),
        exp.settle_rtol,
        exp.settle_max_time_s,
        physical=np.repeat([model == "physical" for model, _, _ in blocks], n),
        shoot=True,
    )
    out = []
    for b, (model, stiffness, inversion) in enumerate(blocks):
        sl = slice(b * n, (b + 1) * n)
        out.append(
            dict(
                model=model,
                stiffness=stiffness,
                inversion=inversion,
                amplitude_Nm=A_tau,
                freq_Hz=F,
                N=N_all[b],
                gain_window=res.gain_window[sl],
                gain_steady=res.gain_steady[sl],
                settled=res.settled[sl],
                steady_periods=res.steady_periods[sl],
                periods=res.periods[sl],
                shooting_periods=res.shooting_periods[sl],
                deflection_max=res.deflection_max[sl],
                status=case_status(
                    res.settled[sl],
                    res.steady_periods[sl],
                    res.deflection_max[sl],
                    nsee.peak_deflection,
                    res.drifting[sl],
                ),
            )
        )
    return out, freqs, members


def _rows(block, freqs, members):
    """Long-format columns for one variant: every grid, amplitude, frequency."""
    n_f = freqs.size
    cols = {
        k: []
        for k in (
            "grid_step_Hz",
            "amplitude_Nm",
            "freq_Hz",
            "gain_eq_dB",
            "gain_steady_dB",
            "settled",
            "steady_periods",
            "periods",
            "shooting_periods",
            "deflection_max_rad",
            "status",
            "N",
        )
    }
    for step, idx in members.items():
        for a_i in range(block["amplitude_Nm"].size // n_f):
            rows = a_i * n_f + idx
            cols["grid_step_Hz"].append(np.full(idx.size, step))
            cols["amplitude_Nm"].append(block["amplitude_Nm"][rows])
            cols["freq_Hz"].append(freqs[idx])
            cols["gain_eq_dB"].append(20 * np.log10(block["gain_window"][rows]))
            cols["gain_steady_dB"].append(20 * np.log10(block["gain_steady"][rows]))
            cols["settled"].append(np.where(block["settled"][rows], "true", "false"))
            cols["steady_periods"].append(block["steady_periods"][rows])
            cols["periods"].append(block["periods"][rows])
            cols["shooting_periods"].append(block["shooting_periods"][rows])
            cols["deflection_max_rad"].append(block["deflection_max"][rows])
            cols["status"].append(block["status"][rows])
            cols["N"].append(block["N"][rows])
    return {k: np.concatenate(v) for k, v in cols.items()}


def build(params):
    blocks, freqs, members = run_sweep(params)
    phys = _rows(blocks[0], freqs, members)
    del phys["N"]
    df_cols = {"stiffness": [], "inversion": [], "N_Nm_per_rad": []}
    parts = []
    for block in blocks[1:]:
        rows = _rows(block, freqs, members)
        size = rows["freq_Hz"].size
        df_cols["stiffness"].append(np.full(size, block["stiffness"]))
        df_cols["inversion"].append(np.full(size, block["inversion"]))
        df_cols["N_Nm_per_rad"].append(rows.pop("N"))
        parts.append(rows)
    dfs = {k: np.concatenate(v) for k, v in df_cols.items()}
    dfs.update({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
    return {"fa_phs.csv": stage.csv_text(phys), "fa_dfs.csv": stage.csv_text(dfs)}


if __name__ == "__main__":
    stage.main(build)
