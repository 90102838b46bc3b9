"""Stage: every time trace in one rerun recording, with a ready layout.

Entities read like the experiment: /<model>/A<amplitude>Nm/f<frequency>Hz/
{tau_act, tau_hb, theta, theta_dot} for model in {physical,
describing_function} (the paper's DF: eq. df at A from eq. nr), on one
``sim_time`` timeline (a duration, s), each run from rest to its steady
state. The trace cases come from results/phsresult.csv and dfsresult.csv;
every case of the coarsest sweep grid is simulated here at
SWEEP_SAMPLES_PER_PERIOD samples per input period (its traces are too large
for results/ as text). /mechanism/<case>/ draws the NSEE of each trace case
in motion: bar R, bar r turned by theta(t), and the n springs coloured by
their tension. Static text documents hold the params, alpha, beta,
N_tau(A) per amplitude, Table II and the steady-state report (nfr.md).
/stepped_sweep/A<amplitude>Nm/{up,down}/ holds each stepped sweep of the
physical model through all its frequencies (results/stepped_sweep_traces.npy),
with the input frequency as a signal of its own. The blueprint opens on the
trace cases, both models overlaid, beside the mechanism; a second tab shows
the stepped sweeps.

Writes ``traces.rrd``. Its bytes carry random chunk ids, so it is
deterministic in content (``rerun rrd compare``), not byte for byte.
"""

import os
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from pipeline import STARTED
from pipeline.params import load_or_exit, sweep_frequencies_hz
from pipeline.stage import publish, read_csv
from pipeline.stepped_sweep import DIRECTIONS, TRACE_COLUMNS
from pipeline.traces import run_both_models

SWEEP_SAMPLES_PER_PERIOD = 50
APPLICATION_ID = "nsea_describing_function"
SIGNALS = {"tau_act": "tau_act_Nm", "tau_hb": "tau_hb_Nm", "theta": "theta_rad", "theta_dot": "omega_rad_per_s"}
MODELS = ("physical", "describing_function")
COLOURS = {"tau_act": 0x7F7F7FFF, "physical": 0x1F77B4FF, "describing_function": 0xD62728FF}


def _name(x):
    return f"{x:g}".replace(".", "_").replace("-", "m")


def case_path(model, amplitude_Nm, freq_hz):
    """Entity path of one run, e.g. /physical/A15Nm/f12Hz."""
    return f"/{model}/A{_name(amplitude_Nm)}Nm/f{_name(freq_hz)}Hz"


def _columns(path):
    cols = read_csv(path)
    return {k: np.array(v, dtype=float) for k, v in cols.items()}


def _cases(table):
    """{(amplitude, freq): trace dict} of a traces CSV."""
    out = {}
    for case in np.unique(table["case"]):
        sel = table["case"] == case
        out[(float(table["amplitude_Nm"][sel][0]), float(table["freq_Hz"][sel][0]))] = {k: v[sel] for k, v in table.items()}
    return out


def sweep_traces(params):
    """Traces of every (model, amplitude, frequency) of the coarsest grid."""
    exp = params.experiment
    amps = np.array(exp.torque_amplitudes_Nm)
    freqs = sweep_frequencies_hz(exp, max(exp.sweep_freq_steps_Hz))
    A, F = np.repeat(amps, freqs.size), np.tile(freqs, amps.size)
    res = run_both_models(params, A, F, SWEEP_SAMPLES_PER_PERIOD)
    out = {}
    for i, trace in enumerate(res.traces):
        model = MODELS[i // A.size]
        j = i % A.size
        out[(model, float(A[j]), float(F[j]))] = trace
    return out


def _send_run(rec, path, trace):
    t = rr.TimeColumn("sim_time", duration=trace["t_s"])
    for signal, column in SIGNALS.items():
        rec.send_columns(f"{path}/{signal}", indexes=[t], columns=rr.Scalars.columns(scalars=trace[column]))


def _series_styles(rec, path, model):
    rec.log(f"{path}/tau_act", rr.SeriesLines(names="tau_act [N m]", colors=COLOURS["tau_act"]), static=True)
    label = "physical" if model == "physical" else "DF"
    rec.log(f"{path}/tau_hb", rr.SeriesLines(names=f"tau_hb {label} [N m]", colors=COLOURS[model]), static=True)
    rec.log(f"{path}/theta", rr.SeriesLines(names=f"theta {label} [rad]", colors=COLOURS[model]), static=True)
    rec.log(f"{path}/theta_dot", rr.SeriesLines(names=f"theta_dot {label} [rad/s]", colors=COLOURS[model]), static=True)


def _send_stepped(rec, params, results):
    """Every stepped sweep, up and down, as one run per lane."""
    rows = np.load(results / "stepped_sweep_traces.npy").astype(float)
    col = {name: 1 + k for k, name in enumerate(TRACE_COLUMNS)}
    for i, a in enumerate(params.experiment.torque_amplitudes_Nm):
        for d, direction in enumerate(DIRECTIONS):
            lane = rows[rows[:, 0] == 2 * i + d]
            path = stepped_path(a, direction)
            trace = {name: lane[:, col[name]] for name in TRACE_COLUMNS}
            _series_styles(rec, path, "physical")
            _send_run(rec, path, trace)
            rec.log(f"{path}/freq_Hz", rr.SeriesLines(names="input frequency [Hz]", colors=COLOURS["tau_act"]), static=True)
            t = rr.TimeColumn("sim_time", duration=trace["t_s"])
            rec.send_columns(f"{path}/freq_Hz", indexes=[t], columns=rr.Scalars.columns(scalars=trace["freq_Hz"]))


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
    t = rr.TimeColumn("sim_time", duration=trace["t_s"])
    bars = np.stack([np.zeros_like(tips_r), tips_r], axis=2).reshape(rows * n, 2, 2)
    rec.send_columns(f"{path}/bar_r", indexes=[t], columns=rr.LineStrips2D.columns(strips=bars, colors=np.full(rows * n, 0xFF7F0EFF, dtype=np.uint32)).partition([n] * rows))
    springs = np.stack([tips_r, np.broadcast_to(tips_R, tips_r.shape)], axis=2).reshape(rows * n, 2, 2)
    force = np.repeat(nsee.spring_force(theta), n)
    colours = _tension_colours(force, nsee.spring_force(nsee.peak_deflection))
    rec.send_columns(f"{path}/springs", indexes=[t], columns=rr.LineStrips2D.columns(strips=springs, colors=colours).partition([n] * rows))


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
    lines += [f"| {a} | {float(x):.6g} | {float(nv):.6g} |" for a, x, nv in zip(op["amplitude_Nm"], op["A_maclaurin_rad"], op["N_maclaurin_Nm_per_rad"])]
    table2 = (results / "table2.md").read_text().split("## How much")[0]
    return "\n".join(lines) + "\n", table2


def blueprint(trace_cases, amplitudes):
    """Opens on the trace cases: torques of both models overlaid, and the mechanism."""
    plots = []
    for a, f in trace_cases:
        phys, df = case_path("physical", a, f), case_path("describing_function", a, f)
        plots.append(
            rrb.TimeSeriesView(
                name=f"+-{a:g} N m, {f:g} Hz: torques",
                origin="/",
                contents=[f"{phys}/tau_act", f"{phys}/tau_hb", f"{df}/tau_hb"],
            )
        )
    mechanisms = [rrb.Spatial2DView(name=f"NSEE +-{a:g} N m, {f:g} Hz", origin=f"/mechanism{case_path('', a, f)[1:]}") for a, f in trace_cases]
    paper = rrb.Horizontal(rrb.Grid(*plots), rrb.Vertical(rrb.Tabs(*mechanisms), rrb.TextDocumentView(origin="/table2", name="Table II")), column_shares=[3, 2], name="paper's traces")
    sweeps = [
        rrb.TimeSeriesView(name=f"+-{a:g} N m, sweep {d}", origin=stepped_path(a, d), contents=[f"{stepped_path(a, d)}/tau_act", f"{stepped_path(a, d)}/tau_hb"])
        for a in amplitudes
        for d in DIRECTIONS
    ]
    stepped = rrb.Horizontal(rrb.Grid(*sweeps, grid_columns=2), rrb.TextDocumentView(origin="/nfr", name="nfr.md"), column_shares=[3, 2], name="stepped sweeps")
    return rrb.Blueprint(rrb.Tabs(paper, stepped), collapse_panels=False)


def write(params, results, path):
    """Build the recording into ``path`` (atomically)."""
    exp = params.experiment
    phys = _cases(_columns(results / "phsresult.csv"))
    dfs = _cases(_columns(results / "dfsresult.csv"))
    sweep = sweep_traces(params)
    rec_id = uuid.uuid5(uuid.NAMESPACE_URL, f"{APPLICATION_ID}/{Path(params.source).read_text()}")
    # no time-driven batching: the chunks, like the content, do not depend on timing
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=rec_id, send_properties=False, batcher_config=rr.ChunkBatcherConfig.NEVER())
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        rec.save(tmp, default_blueprint=blueprint(exp.trace_cases_Nm_Hz, exp.torque_amplitudes_Nm))
        params_doc, table2_doc = _documents(params, results)
        rec.log("/params", rr.TextDocument(params_doc, media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log("/table2", rr.TextDocument(table2_doc, media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log("/nfr", rr.TextDocument((results / "nfr.md").read_text(), media_type=rr.MediaType.MARKDOWN), static=True)
        _send_stepped(rec, params, results)
        logged = set()
        for model, traces in (("physical", phys), ("describing_function", dfs)):
            for (a, f), trace in traces.items():
                path_ = case_path(model, a, f)
                _series_styles(rec, path_, model)
                _send_run(rec, path_, trace)
                logged.add((model, a, f))
        for (model, a, f), trace in sweep.items():
            if (model, a, f) in logged:  # a trace case, already logged at its finer sampling
                continue
            path_ = case_path(model, a, f)
            _series_styles(rec, path_, model)
            _send_run(rec, path_, trace)
        for (a, f), trace in phys.items():
            _send_mechanism(rec, f"/mechanism{case_path('', a, f)[1:]}", params.nsee, trace)
        rec.flush()
        rec.disconnect()
        publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m pipeline.recording PARAMS RESULTS", file=sys.stderr)
        return 2
    params = load_or_exit(argv[0])
    out = Path(argv[1]) / "traces.rrd"
    write(params, Path(argv[1]), out)
    print(f"wrote {out} in {time.perf_counter() - STARTED:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
