"""Stage: every time trace in one rerun recording, with a ready layout.

Entities read like the experiment: /<model>/A<amplitude>Nm/f<frequency>Hz/
{torques: tau_act, tau_hb; motion: theta, theta_dot} for model in {physical,
describing_function} (the paper's DF: eq. df at A from eq. nr; tau_act the
physical run's only: the input is the same), a series each, on one
``sim_time`` timeline (a duration, s), each run from rest to its steady
state (or, for a physical run that the sweep's shooting settled, to where
its steady state was solved: pipeline.solvers.simulate's ``shoot``, as in
fa_phs.csv). The trace cases come from results/phsresult.csv and dfsresult.csv;
every case of the coarsest sweep grid is simulated here, sampled
SAMPLES_PER_FASTEST_CYCLE times per cycle of the model's fastest natural
frequency and at least SAMPLES_PER_INPUT_PERIOD times per input period, so
that the ringing of a low-frequency case shows as well as a fast input
(its traces are too large for results/ as text; the recording stays
small enough to open quickly). Each case entity carries its metadata
(amplitude, frequency, model, period, both gains by their definitions,
status) as properties the viewer's selection panel shows. /mechanism/<case>/ draws the NSEE of each trace case
in motion: bar R, bar r turned by theta(t), and the n springs coloured by
their tension. Static text documents hold the params, alpha, beta,
N_tau(A) per amplitude, Table II and the steady-state report (nfr.md).
/steady_state/ holds the steady-state branches in 3D (frequency [Hz],
A_tau [N m], gain [dB]): the symmetric orbit's, the asymmetric and the
subharmonic families', stable and unstable runs told apart, with the
bifurcation points and the settled runs from rest; a tab of its own.
/stepped_sweep/A<amplitude>Nm/{up,down}/ holds each stepped sweep of the
physical model through all its frequencies (results/stepped_sweep_traces.npy),
with the input frequency as a signal of its own, a row where it changes
(drawn as steps). The blueprint opens on the
trace cases, titled as the paper's panels, both models overlaid over each
case's whole run (whatever the time cursor), beside the mechanism, with the
time panel paused at t = 0 and the paper's time span selected; a second tab
shows the stepped sweeps, each over its whole run.

Writes ``traces.rrd``. Its bytes carry random chunk ids, so it is
deterministic in content (``rerun rrd compare``), not byte for byte.
"""

import sys
import time
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from pipeline import STARTED
from pipeline.build.stage import atomic_path, parse_args, read_columns, read_csv
from pipeline.model.describing_function import df_stiffness
from pipeline.model.numbering import eq, fig_number, panel
from pipeline.model.params import load_or_exit, sweep_frequencies_hz
from pipeline.model.result_names import MODELS, PAPER_DF, SWEEP_DIRECTIONS, SWEEP_TRACE_COLUMNS
from pipeline.solvers.simulate import case_status, fastest_natural_frequency, run_both_models

WRITES = {
    "traces.rrd": "a rerun recording of every trace case and every case of the coarsest sweep grid, both models, from rest to steady state (a physical run settled by shooting, as in `fa_phs.csv`, to where its steady state was solved: metadata `shooting_periods`; each run's `torques` and `motion` entities, a series per signal and a row per sample: 4 samples per cycle of the fastest natural frequency, at least 8 per input period; the trace cases at the 100 per period of `phsresult.csv`; the input `tau_act` once per case, under the physical run), each with its metadata (gains by definition, status, period), the stepped sweeps, the steady-state branches of every family in 3D (`/steady_state`: frequency, amplitude, gain; stable and unstable runs, bifurcation points, settled runs from rest), the NSEE in motion, and a blueprint that opens on the paper's panels; `make view` opens it, `make test-viewer` checks it in headless Chromium. Deterministic in content (`rerun rrd compare --unordered`), not byte for byte",
}
READS = (
    "phsresult.csv",
    "dfsresult.csv",
    "operating_points.csv",
    "table2.md",
    "stepped_sweeps.csv",
    "stepped_jumps.csv",
    "stepped_drift.csv",
    "stepped_sweep_traces.npy",
    "nfr.md",
    "nfr_branches.csv",
    "asymmetric.csv",
    "subharmonics.csv",
    "bifurcations.csv",
    "fa_phs.csv",
)

SAMPLES_PER_FASTEST_CYCLE = 4  # the ringing at a natural frequency, resolved
SAMPLES_PER_INPUT_PERIOD = 8  # and never fewer per input period: the forced waveform's shape
# Samples per signal the sweep runs may take at most (all running to the time
# limit); the paper's actuator needs 5.7e5, and records 2.3e5 (traces.rrd 36 MB).
SAMPLE_BUDGET = 600_000
TIMELINE = "sim_time"
APPLICATION_ID = "nsea_describing_function"
SIGNALS = {"tau_act": "tau_act_Nm", "tau_hb": "tau_hb_Nm", "theta": "theta_rad", "theta_dot": "omega_rad_per_s"}
UNITS = {"tau_act": "N m", "tau_hb": "N m", "theta": "rad", "theta_dot": "rad/s"}
DF_SIGNALS = [k for k in SIGNALS if k != "tau_act"]  # a DF run's: its input is the physical run's
MECHANISM_EVERY = 2  # the NSEE in motion at every other trace sample: 50 frames per input period
# A run's entities: the torques its views show, and the motion (one row per sample each).
GROUPS = {"torques": ("tau_act", "tau_hb"), "motion": ("theta", "theta_dot")}
COLOURS = {"tau_act": 0x7F7F7FFF, "physical": 0x1F77B4FF, "describing_function": 0xD62728FF}
# The steady-state map in 3D (frequency [Hz], A_tau [N m], gain [dB]): a family's stable runs in its
# Okabe-Ito colour, its unstable ones thin and grey; the bifurcation points and the settled from-rest runs.
FAMILY_COLOURS = {"symmetric": 0x0072B2FF, "asymmetric": 0x56B4E9FF, "subharmonic": 0xCC79A7FF}
UNSTABLE_COLOUR, POINT_COLOUR, REST_COLOUR, ZERO_DB_COLOUR = 0x999999FF, 0xD55E00FF, 0x009E73FF, 0x000000FF
STEADY = "/steady_state"
STEADY_LEGEND = """# Steady states

x: input frequency [Hz], y: torque amplitude A_tau [N m], z: steady-state gain [dB] (RMS, Sec. IV): each branch at its amplitude, from `nfr_branches.csv` (multi-harmonic balance), `asymmetric.csv` and `subharmonics.csv`.

- **blue**: the symmetric period-1 orbit, stable
- **sky blue**: the asymmetric families (one of each mirror pair), stable
- **pink**: the 1:nu subharmonic families, stable
- **grey, thin**: unstable orbits
- **vermillion points**: bifurcation points (`bifurcations.csv`; hover for the kind)
- **green points**: the settled runs from rest (`fa_phs.csv`, finest grid)
- **black lines**: 0 dB at each amplitude

Look along the amplitude axis to overlay the frequency responses; the 0 dB line crossings are the bandwidths of `nfr.md`.
"""


def _name(x):
    return f"{x:g}".replace(".", "_").replace("-", "m")


def case_path(model, amplitude_Nm, freq_hz):
    """Entity path of one run, e.g. /physical/A15Nm/f12Hz."""
    return f"/{model}/A{_name(amplitude_Nm)}Nm/f{_name(freq_hz)}Hz"


def _cases(table):
    """{(amplitude, freq): trace dict} of a traces CSV."""
    out = {}
    for case in np.unique(table["case"]):
        sel = table["case"] == case
        out[(float(table["amplitude_Nm"][sel][0]), float(table["freq_Hz"][sel][0]))] = {
            k: v[sel] for k, v in table.items()
        }
    return out


def samples_per_period(params, amplitude_Nm, freq_hz):
    """Samples per input period of each case: SAMPLES_PER_FASTEST_CYCLE per cycle of its fastest motion, at least SAMPLES_PER_INPUT_PERIOD.

    The fastest motion is the input, or the model's fastest natural frequency
    (the exact law's largest tangent stiffness; the DF's N_tau(A)) where that
    is faster: a case at 1 Hz rings near it and needs it sampled. Where the
    recording could then exceed SAMPLE_BUDGET samples per signal (every case
    running to the time limit: a stiff, light actuator swept far below its
    natural frequency), every rate is scaled down to fit, to no fewer than
    SAMPLES_PER_INPUT_PERIOD per input period.

    Returns
    -------
    dict
        {model: ndarray of int, shape (n,)} for the MODELS.
    """
    J = params.actuator.J_act
    physical = fastest_natural_frequency(params.nsee, J) / (2 * np.pi)
    df = np.sqrt(df_stiffness(params.nsee, amplitude_Nm, *PAPER_DF) / J) / (2 * np.pi)
    rate = {
        "physical": np.maximum(freq_hz, physical),
        "describing_function": np.maximum(freq_hz, df),
    }  # fastest cycles per second
    worst = (
        sum(np.maximum(SAMPLES_PER_INPUT_PERIOD * freq_hz, SAMPLES_PER_FASTEST_CYCLE * r).sum() for r in rate.values())
        * params.experiment.settle_max_time_s
    )
    scale = min(1.0, SAMPLE_BUDGET / worst)
    return {
        m: np.maximum(SAMPLES_PER_INPUT_PERIOD, np.ceil(scale * SAMPLES_PER_FASTEST_CYCLE * r / freq_hz)).astype(int)
        for m, r in rate.items()
    }


def sweep_traces(params):
    """Traces and metadata of every (model, amplitude, frequency) of the coarsest grid and of the trace cases.

    Returns ``({(model, A_tau, f): trace}, {(model, A_tau, f): metadata})``.
    """
    exp = params.experiment
    amps = np.array(exp.torque_amplitudes_Nm)
    freqs = sweep_frequencies_hz(exp, max(exp.sweep_freq_steps_Hz))
    A_tau = np.concatenate([np.repeat(amps, freqs.size), [a for a, _ in exp.trace_cases_Nm_Hz]])
    F = np.concatenate([np.tile(freqs, amps.size), [f for _, f in exp.trace_cases_Nm_Hz]])
    spp = samples_per_period(params, A_tau, F)
    # the grid's runs as the sweep ran them (shot); a trace case's as phsresult.csv's trace, which it describes
    res = run_both_models(
        params, A_tau, F, np.concatenate([spp[m] for m in MODELS]), shoot=np.arange(A_tau.size) < amps.size * freqs.size
    )
    status = case_status(res.settled, res.steady_periods, res.deflection_max, params.nsee.peak_deflection, res.drifting)
    traces, meta = {}, {}
    for i, trace in enumerate(res.traces):
        model, j = MODELS[i // A_tau.size], i % A_tau.size
        key = (model, float(A_tau[j]), float(F[j]))
        traces[key] = trace
        meta[key] = {
            "model": f"physical (exact law, eq. {eq('tns')})"
            if model == "physical"
            else f"describing function (eq. {eq('df')} at A from eq. {eq('nr')})",
            "torque_amplitude_Nm": float(A_tau[j]),
            "input_frequency_Hz": float(F[j]),
            "input_period_s": 1.0 / float(F[j]),
            "gain_window_dB": 20 * np.log10(res.gain_window[i]),
            "gain_steady_state_dB": 20 * np.log10(res.gain_steady[i]),
            "gain_definitions": f"window: eq. {eq('gain')}, RMS(tau_hb)/RMS(tau_act) over [T, 2T] from rest; steady state: the same ratio over the settled period",
            "status": str(status[i]),
            "steady_period_input_periods": int(res.steady_periods[i]),
            "periods_simulated": int(res.periods[i]),
            "shooting_periods": int(res.shooting_periods[i]),
            "samples_per_input_period": int(np.concatenate([spp[m] for m in MODELS])[i]),
        }
    return traces, meta


def series_path(path, signal):
    """The entity holding ``signal`` of the run at ``path``: its GROUPS entry."""
    return f"{path}/{next(g for g, members in GROUPS.items() if signal in members)}"


def _send_run(rec, path, trace, signals, model, steps=()):
    """One run's signals, an entity per GROUPS entry (the ones in ``signals``), one row per sample.

    ``steps`` (name, column, label): piecewise-constant signals, each an
    entity of its own with a row where it changes, drawn as steps. A row of
    several scalars instead of a row per signal: a row costs a row id and a
    time stamp, which cost more than the value.
    """
    label = "physical" if model == "physical" else "DF"
    t = rr.TimeColumn(TIMELINE, duration=trace["t_s"])
    for group, members in GROUPS.items():
        mine = [x for x in members if x in signals]
        names = [f"{x} [N m]" if x == "tau_act" else f"{x} {label} [{UNITS[x]}]" for x in mine]
        colours = [COLOURS["tau_act"] if x == "tau_act" else COLOURS[model] for x in mine]
        rec.log(f"{path}/{group}", rr.SeriesLines(names=names, colors=colours), static=True)
        rec.send_columns(
            f"{path}/{group}",
            indexes=[t],
            columns=rr.Scalars.columns(scalars=np.column_stack([trace[SIGNALS[x]] for x in mine])),
        )
    for name, column, label_ in steps:
        value = trace[column]
        keep = np.r_[True, value[1:] != value[:-1]]  # where it changes
        keep[-1] = True  # and the last sample: the line runs to the end
        rec.log(
            f"{path}/{name}",
            rr.SeriesLines(
                names=label_, colors=COLOURS["tau_act"], interpolation_mode=rr.components.InterpolationMode.StepAfter
            ),
            static=True,
        )
        rec.send_columns(
            f"{path}/{name}",
            indexes=[rr.TimeColumn(TIMELINE, duration=trace["t_s"][keep])],
            columns=rr.Scalars.columns(scalars=value[keep]),
        )


def _send_stepped(rec, params, rows):
    """Every stepped sweep, up and down, as one run per lane (rows of results/stepped_sweep_traces.npy)."""
    col = {name: 1 + k for k, name in enumerate(SWEEP_TRACE_COLUMNS)}
    for i, a in enumerate(params.experiment.torque_amplitudes_Nm):
        for d, direction in enumerate(SWEEP_DIRECTIONS):
            lane = rows[rows[:, 0] == 2 * i + d]
            trace = {name: lane[:, col[name]] for name in SWEEP_TRACE_COLUMNS}
            _send_run(
                rec,
                stepped_path(a, direction),
                trace,
                list(SIGNALS),
                "physical",
                steps=[("freq_Hz", "freq_Hz", "input frequency [Hz]")],
            )


def stable_runs(stable, piece):
    """(start, stop, stable) of each run of one stability within one piece; neighbouring runs share their boundary point."""
    out, start = [], 0
    n = stable.size
    for i in range(1, n + 1):
        if i == n or piece[i] != piece[i - 1] or stable[i] != stable[i - 1]:
            shared = i < n and piece[i] == piece[i - 1]  # the curve is continuous across a change of stability
            out.append((start, min(i + 1, n) if shared else i, bool(stable[start])))
            start = i
    return out


def steady_state_path(family, amplitude_Nm, nu=1):
    """Entity path of one family's branches at one amplitude, e.g. /steady_state/symmetric/A15Nm."""
    name = family if nu == 1 else f"{family}_1_{nu}"
    return f"{STEADY}/{name}/A{_name(amplitude_Nm)}Nm"


def _send_steady_states(rec, params, results):
    """The steady-state branches of every family as 3D line strips (f [Hz], A_tau [N m], gain [dB])."""
    rec.log(STEADY, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    br = read_columns(results / "nfr_branches.csv")
    hb = br["method"] == "multiharmonic"
    tables = [("symmetric", {k: v[hb] for k, v in br.items()}, "piece")]
    tables.append(("asymmetric", read_columns(results / "asymmetric.csv"), "family"))
    tables.append(("subharmonic", read_columns(results / "subharmonics.csv"), "family"))
    for family, table, piece in tables:
        nus = table["nu"] if "nu" in table else np.ones(table["amplitude_Nm"].size, dtype=int)
        for a, nu in sorted(set(zip(table["amplitude_Nm"], nus))):
            on = (table["amplitude_Nm"] == a) & (nus == nu)
            f, g = table["freq_Hz"][on], table["gain_dB"][on]
            xyz = np.stack([f, np.full(f.size, a), g], axis=-1)
            runs = stable_runs(table["stable"][on] == "true", table[piece][on])
            rec.log(
                steady_state_path(family, a, int(nu)),
                rr.LineStrips3D(
                    [xyz[i:j] for i, j, _ in runs],
                    colors=np.array(
                        [FAMILY_COLOURS[family] if ok else UNSTABLE_COLOUR for _, _, ok in runs], dtype=np.uint32
                    ),
                    radii=[rr.Radius.ui_points(2.0 if ok else 1.0) for _, _, ok in runs],
                ),
                static=True,
            )
    exp = params.experiment
    amps = np.asarray(exp.torque_amplitudes_Nm, dtype=float)
    rec.log(
        f"{STEADY}/zero_dB",
        rr.LineStrips3D(
            [[[exp.sweep_freq_min_Hz, a, 0.0], [exp.sweep_freq_max_Hz, a, 0.0]] for a in amps],
            colors=ZERO_DB_COLOUR,
            radii=rr.Radius.ui_points(0.5),
        ),
        static=True,
    )
    b = read_columns(results / "bifurcations.csv")
    gains = _gain_at(tables, b)
    bif = {k: v[np.isfinite(gains)] for k, v in b.items()}
    rec.log(
        f"{STEADY}/bifurcations",
        rr.Points3D(
            np.stack([bif["freq_Hz"], bif["amplitude_Nm"], gains[np.isfinite(gains)]], axis=-1),
            colors=POINT_COLOUR,
            radii=rr.Radius.ui_points(4.0),
            labels=[f"{k} ({fam})" for k, fam in zip(bif["kind"], bif["family"])],
            show_labels=False,
        ),
        static=True,
    )
    phs = read_columns(results / "fa_phs.csv")
    fine = (phs["grid_step_Hz"] == phs["grid_step_Hz"].min()) & (phs["status"] == "settled")
    rec.log(
        f"{STEADY}/from_rest",
        rr.Points3D(
            np.stack([phs["freq_Hz"][fine], phs["amplitude_Nm"][fine], phs["gain_steady_dB"][fine]], axis=-1),
            colors=REST_COLOUR,
            radii=rr.Radius.ui_points(2.5),
        ),
        static=True,
    )


def _gain_at(tables, bif):
    """Gain [dB] of each bifurcation point: its family's branch point nearest in frequency at its amplitude."""
    out = np.empty(bif["freq_Hz"].size)
    for i, (a, f, fam) in enumerate(zip(bif["amplitude_Nm"], bif["freq_Hz"], bif["family"])):
        name, _, nu = fam.partition("_1_")  # subharmonic_1_nu
        table = next(t for n, t, _ in tables if n == name)
        on = table["amplitude_Nm"] == a
        on = np.flatnonzero(on & (table["nu"] == int(nu)) if nu else on)
        out[i] = table["gain_dB"][on[np.argmin(np.abs(table["freq_Hz"][on] - f))]] if on.size else np.nan
    return out


def stepped_path(amplitude_Nm, direction):
    """Entity path of one stepped sweep, e.g. /stepped_sweep/A15Nm/up."""
    return f"/stepped_sweep/A{_name(amplitude_Nm)}Nm/{direction}"


def _tension_colours(force, f_max):
    """RGBA (uint32) from blue (slack) to red (f_max) for each tension."""
    x = np.clip(force / f_max, 0.0, 1.0)
    r, g, b = (255 * x).astype(np.uint32), (80 * (1 - x)).astype(np.uint32), (255 * (1 - x)).astype(np.uint32)
    return (r << 24) | (g << 16) | (b << 8) | np.uint32(255)


def _send_mechanism(rec, path, nsee, trace):
    """The NSEE of one case in motion, in mm: bar R fixed, bar r and springs follow theta."""
    n, R, r = nsee.n_springs, nsee.R * 1e3, nsee.r * 1e3
    arms = 2 * np.pi * np.arange(n) / n
    theta = trace["theta_rad"]
    rows = theta.size
    bar_R = [[[0.0, 0.0], [R * np.cos(a), R * np.sin(a)]] for a in arms]
    rec.log(f"{path}/bar_R", rr.LineStrips2D(bar_R, colors=0x1F77B4FF, radii=1.5), static=True)
    tips_R = np.stack([R * np.cos(arms), R * np.sin(arms)], axis=-1)  # (n, 2)
    ang = theta[:, None] + arms[None, :]
    tips_r = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)  # (rows, n, 2)
    t = rr.TimeColumn(TIMELINE, duration=trace["t_s"])
    bars = np.stack([np.zeros_like(tips_r), tips_r], axis=2).reshape(rows * n, 2, 2)
    rec.send_columns(
        f"{path}/bar_r",
        indexes=[t],
        columns=rr.LineStrips2D.columns(strips=bars, colors=np.full(rows * n, 0xFF7F0EFF, dtype=np.uint32)).partition(
            [n] * rows
        ),
    )
    springs = np.stack([tips_r, np.broadcast_to(tips_R, tips_r.shape)], axis=2).reshape(rows * n, 2, 2)
    force = np.repeat(nsee.spring_force(theta), n)
    colours = _tension_colours(force, nsee.spring_force(nsee.peak_deflection))
    rec.send_columns(
        f"{path}/springs",
        indexes=[t],
        columns=rr.LineStrips2D.columns(strips=springs, colors=colours).partition([n] * rows),
    )


def _documents(params, results):
    nsee, act = params.nsee, params.actuator
    op = read_csv(results / "operating_points.csv")
    lines = [
        f"# Params: `{params.source}` (SI)",
        "",
        f"- J_act = {act.J_act!r} kg m^2, D_act = {act.D_act!r} N m s/rad",
        f"- n = {nsee.n_springs}, k_s = {nsee.k_s!r} N/m, R = {nsee.R!r} m, r = {nsee.r!r} m",
        f"- alpha = {nsee.alpha!r} rad^2, beta = {nsee.beta!r} m^2, n k_s beta = {nsee.torque_scale!r} N m",
        "",
        "| A_tau [N m] | A (eq. nr) [rad] | N_tau(A), eq. (df) [N m/rad] |",
        "|---|---|---|",
    ]
    lines += [
        f"| {a} | {float(x):.6g} | {float(nv):.6g} |"
        for a, x, nv in zip(op["amplitude_Nm"], op["A_maclaurin_rad"], op["N_maclaurin_Nm_per_rad"])
    ]
    table2 = (results / "table2.md").read_text()  # the whole report: the view scrolls
    return "\n".join(lines) + "\n", table2


def panel_title(k, amplitude_Nm, freq_hz):
    """The paper's panel of trace case k, e.g. "Figs. 6 and 8 (a): +-15 N m, 2 Hz"."""
    figs = f"Figs. {fig_number('phsresult')[len('Fig. ') :]} and {fig_number('dfsresult')[len('Fig. ') :]}"
    return f"{figs} {panel(k)}: +-{amplitude_Nm:g} N m, {freq_hz:g} Hz"


def _whole_run(end_s):
    """A view's visible range: the whole run from rest, wherever the time cursor is."""
    start = rrb.TimeRangeBoundary(0, kind="absolute")
    return rrb.VisibleTimeRange(
        TIMELINE, start=start, end=rrb.TimeRangeBoundary(int(round(end_s * 1e9)), kind="absolute")
    )


def blueprint(trace_cases, run_end_s, amplitudes, sweep_end_s, frame_mm, steady_bounds=None):
    """Opens on the trace cases: torques of both models overlaid over each whole run, and the mechanism.

    ``run_end_s`` is the end [s] of each trace case's longer run (both models),
    ``sweep_end_s`` that of the longest stepped sweep; ``frame_mm`` the
    half-width of the mechanism views; ``steady_bounds`` ((f_min, f_max)
    [Hz], A_max [N m], (g_min, g_max) [dB]) frames the steady-state map's
    3D view, looked at from the low-amplitude side.
    """
    plots, mechanisms = [], []
    for k, ((a, f), end) in enumerate(zip(trace_cases, run_end_s)):
        phys, df = case_path("physical", a, f), case_path("describing_function", a, f)
        plots.append(
            rrb.TimeSeriesView(
                name=panel_title(k, a, f),
                origin="/",
                contents=[series_path(phys, "tau_hb"), series_path(df, "tau_hb")],
                time_ranges=_whole_run(end),
            )
        )
        mechanisms.append(
            rrb.Spatial2DView(
                name=f"NSEE {panel(k)}: +-{a:g} N m, {f:g} Hz",
                origin=f"/mechanism{case_path('', a, f)[1:]}",
                visual_bounds=rrb.VisualBounds2D(x_range=[-frame_mm, frame_mm], y_range=[-frame_mm, frame_mm]),
            )
        )
    paper = rrb.Horizontal(
        rrb.Grid(*plots),
        rrb.Vertical(rrb.Tabs(*mechanisms), rrb.TextDocumentView(origin="/table2", name="Table II")),
        column_shares=[3, 2],
        name="paper's traces",
    )
    sweeps = [
        rrb.TimeSeriesView(
            name=f"+-{a:g} N m, sweep {d}",
            origin=stepped_path(a, d),
            contents=[series_path(stepped_path(a, d), "tau_hb")],
            time_ranges=_whole_run(sweep_end_s),
        )
        for a in amplitudes
        for d in SWEEP_DIRECTIONS
    ]
    stepped = rrb.Horizontal(
        rrb.Grid(*sweeps, grid_columns=2),
        rrb.TextDocumentView(origin="/nfr", name="nfr.md"),
        column_shares=[3, 2],
        name="stepped sweeps",
    )
    tabs = [paper, stepped]
    if steady_bounds is not None:
        (f_lo, f_hi), a_max, (g_lo, g_hi) = steady_bounds
        target = [(f_lo + f_hi) / 2, a_max / 2, (g_lo + g_hi) / 2]
        eye = rrb.EyeControls3D(
            position=[target[0], -2.5 * max(f_hi - f_lo, a_max), target[2] + (g_hi - g_lo)],
            look_target=target,
            eye_up=[0.0, 0.0, 1.0],
        )
        view = rrb.Spatial3DView(
            origin=STEADY, name="steady states: frequency [Hz], A_tau [N m], gain [dB]", eye_controls=eye
        )
        tabs.append(
            rrb.Horizontal(
                view,
                rrb.TextDocumentView(origin=f"{STEADY}_legend", name="legend"),
                column_shares=[3, 1],
                name="steady states",
            )
        )
    span_ns = int(round(max(run_end_s) * 1e9))
    time_panel = rrb.TimePanel(
        timeline=TIMELINE, play_state="paused", time_selection=rrb.components.AbsoluteTimeRange(0, span_ns)
    )
    return rrb.Blueprint(rrb.Tabs(*tabs), time_panel, collapse_panels=False)


def write(params, results, path):
    """Build the recording into ``path`` (atomically)."""
    exp = params.experiment
    phys = _cases(read_columns(results / "phsresult.csv"))
    dfs = _cases(read_columns(results / "dfsresult.csv"))
    sweep, meta = sweep_traces(params)
    run_end_s = [max(phys[c]["t_s"][-1], dfs[c]["t_s"][-1]) for c in map(tuple, exp.trace_cases_Nm_Hz)]
    frame_mm = 1.15 * max(params.nsee.R, params.nsee.r) * 1e3
    rec_id = uuid.uuid5(uuid.NAMESPACE_URL, f"{APPLICATION_ID}/{Path(params.source).read_text()}")
    # no time-driven batching: the chunks, like the content, do not depend on timing
    rec = rr.RecordingStream(
        APPLICATION_ID, recording_id=rec_id, send_properties=False, batcher_config=rr.ChunkBatcherConfig.NEVER()
    )
    with atomic_path(path) as tmp:
        stepped = np.load(results / "stepped_sweep_traces.npy").astype(float)
        sweep_end_s = float(stepped[:, 1 + SWEEP_TRACE_COLUMNS.index("t_s")].max())
        gains = read_columns(results / "nfr_branches.csv")["gain_dB"]
        bounds = (
            (exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz),
            float(max(exp.torque_amplitudes_Nm)),
            (float(np.min(gains, initial=0.0)), float(np.max(gains, initial=0.0))),
        )
        rec.save(
            tmp,
            default_blueprint=blueprint(
                exp.trace_cases_Nm_Hz, run_end_s, exp.torque_amplitudes_Nm, sweep_end_s, frame_mm, bounds
            ),
        )
        params_doc, table2_doc = _documents(params, results)
        rec.log("/params", rr.TextDocument(params_doc, media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log("/table2", rr.TextDocument(table2_doc, media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log(
            "/nfr", rr.TextDocument((results / "nfr.md").read_text(), media_type=rr.MediaType.MARKDOWN), static=True
        )
        _send_stepped(rec, params, stepped)
        _send_steady_states(rec, params, results)
        rec.log(f"{STEADY}_legend", rr.TextDocument(STEADY_LEGEND, media_type=rr.MediaType.MARKDOWN), static=True)
        traces = {
            (model, a, f): trace
            for model, cases in (("physical", phys), ("describing_function", dfs))
            for (a, f), trace in cases.items()
        }
        # a trace case keeps its finer sampling
        traces.update({key: trace for key, trace in sweep.items() if key not in traces})
        for (model, a, f), trace in traces.items():
            path_ = case_path(model, a, f)
            # each value as a list of one: rerun converts a list to arrow at once, and a bare scalar only after a failed try
            rec.log(path_, rr.AnyValues(**{k: [v] for k, v in meta[(model, a, f)].items()}), static=True)
            # the input is the same for both models: the physical run's tau_act shows it
            _send_run(rec, path_, trace, list(SIGNALS) if model == "physical" else DF_SIGNALS, model)
        for (a, f), trace in phys.items():
            _send_mechanism(
                rec,
                f"/mechanism{case_path('', a, f)[1:]}",
                params.nsee,
                {k: v[::MECHANISM_EVERY] for k, v in trace.items()},
            )
        rec.flush()
        rec.disconnect()


def main(argv=None):
    args = parse_args(("PARAMS", "RESULTS"), argv)
    params = load_or_exit(args.params)
    out = Path(args.results) / "traces.rrd"
    write(params, Path(args.results), out)
    print(f"wrote {out} in {time.perf_counter() - STARTED:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
