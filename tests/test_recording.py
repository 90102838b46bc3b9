"""results/traces.rrd, read back with rerun's own reader."""

import subprocess

import numpy as np
import pytest
from conftest import REPO
from rerun.chunk import RrdReader

from pipeline.build.stage import read_columns, read_csv
from pipeline.model.params import sweep_frequencies_hz
from pipeline.model.result_names import SWEEP_DIRECTIONS, SWEEP_TRACE_COLUMNS
from pipeline.stages.recording import (
    DF_SIGNALS,
    FAMILY_COLOURS,
    GROUPS,
    READS,
    SAMPLES_PER_FASTEST_CYCLE,
    SAMPLES_PER_INPUT_PERIOD,
    SIGNALS,
    STEADY,
    case_path,
    series_path,
    steady_state_path,
    stepped_path,
)

RERUN = REPO / ".venv" / "bin" / "rerun"


@pytest.fixture(scope="module")
def recording(reference):
    reader = RrdReader(reference / "results" / "traces.rrd")
    chunks = {}
    for chunk in reader.store().stream().to_chunks():
        chunks.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return reader, chunks


def _column(batches, name):
    out = []
    for b in batches:
        cols = [n for n in b.schema.names if n == name or n.endswith(name)]
        if cols:
            col = b.column(b.schema.names.index(cols[0]))
            out += (col.cast("int64") if name == "sim_time" else col).to_pylist()  # durations in ns
    return out


def _series(chunks, path, signal, signals):
    """(t [s], values) of one signal of the run at ``path`` that records ``signals``, sorted by time.

    The signal's entity holds the run's signals of its GROUPS entry, a series each, in that order.
    """
    group = next(g for g, members in GROUPS.items() if signal in members)
    mine = [x for x in GROUPS[group] if x in signals]
    batches = chunks[series_path(path, signal)]
    rows = [r for r in _column(batches, "scalars") if r is not None]
    t = np.array(_column(batches, "sim_time"), dtype=float) * 1e-9
    assert all(len(r) == len(mine) for r in rows), (path, {len(r) for r in rows})
    order = np.argsort(t, kind="stable")
    return t[order], np.array([r[mine.index(signal)] for r in rows])[order]


def test_every_case_is_recorded(paper, recording):
    _, chunks = recording
    exp = paper.experiment
    cases = [(a, f) for a in exp.torque_amplitudes_Nm for f in sweep_frequencies_hz(exp, max(exp.sweep_freq_steps_Hz))]
    cases += list(exp.trace_cases_Nm_Hz)
    for model, signals in (("physical", list(SIGNALS)), ("describing_function", DF_SIGNALS)):
        for a, f in cases:
            # a series per signal: a DF run's input is the physical run's, recorded once
            for signal in signals:
                t, _ = _series(chunks, case_path(model, a, f), signal, signals)
                assert t.size > 1, (model, a, f, signal)
    assert "tau_act" not in DF_SIGNALS
    for a, f in exp.trace_cases_Nm_Hz:
        for part in ("bar_R", "bar_r", "springs"):
            assert f"/mechanism{case_path('', a, f)[1:]}/{part}" in chunks
    assert "/params" in chunks and "/table2" in chunks


def test_a_trace_equals_the_results_csv(reference, recording):
    _, chunks = recording
    table = read_csv(reference / "results" / "phsresult.csv")
    sel = [
        i for i, (a, f) in enumerate(zip(table["amplitude_Nm"], table["freq_Hz"])) if float(a) == 15 and float(f) == 2
    ]
    expected = np.array(table["tau_hb_Nm"], dtype=float)[sel]
    t_expected = np.array(table["t_s"], dtype=float)[sel]
    t, values = _series(chunks, case_path("physical", 15, 2), "tau_hb", list(SIGNALS))
    np.testing.assert_allclose(t, t_expected, atol=1e-9)
    np.testing.assert_allclose(values, expected, rtol=2**-23, atol=2**-23 * np.max(np.abs(expected)))


def test_sweep_runs_sample_the_fastest_motion(paper, recording):
    # every run at least SAMPLES_PER_FASTEST_CYCLE samples per cycle of the largest
    # small-signal natural frequency, and SAMPLES_PER_INPUT_PERIOD per input period:
    # the physical model's from the exact law's largest tangent stiffness
    # (found here on a fine grid), the DF model's from N_tau(A)
    _, chunks = recording
    theta = np.linspace(0.0, paper.nsee.peak_deflection, 20001)
    f_nat_physical = np.sqrt(np.max(np.gradient(paper.nsee.torque(theta), theta)) / paper.actuator.J_act) / (2 * np.pi)
    for a, f in ((3, 7), (9, 33), (1, 40), (15, 1)):
        t, _ = _series(chunks, case_path("physical", a, f), "theta", list(SIGNALS))
        rate = max(SAMPLES_PER_INPUT_PERIOD * f, SAMPLES_PER_FASTEST_CYCLE * f_nat_physical)
        assert t.size - 1 >= rate * t.max() * 0.99, (a, f)
        t, _ = _series(chunks, case_path("describing_function", a, f), "theta", DF_SIGNALS)
        assert t.size - 1 >= SAMPLES_PER_INPUT_PERIOD * f * t.max() * 0.99, (a, f)


def test_each_case_carries_its_metadata(paper, reference, recording):
    # amplitude, frequency, model, both gains and the status, as in the sweep stage's results
    _, chunks = recording
    table = read_csv(reference / "results" / "fa_phs.csv")
    coarsest = max(paper.experiment.sweep_freq_steps_Hz)
    rows = [i for i, g in enumerate(table["grid_step_Hz"]) if float(g) == coarsest]
    for i in rows[:: max(1, len(rows) // 40)]:
        a, f = float(table["amplitude_Nm"][i]), float(table["freq_Hz"][i])
        meta = {}
        for batch in chunks[case_path("physical", a, f)]:
            for name in batch.schema.names:
                column = batch.column(batch.schema.names.index(name)).to_pylist()
                meta[name.rsplit(":", 1)[-1]] = column[0][0] if isinstance(column[0], list) else column[0]
        assert meta["torque_amplitude_Nm"] == a and meta["input_frequency_Hz"] == f
        assert meta["status"] == table["status"][i], (a, f)
        assert abs(meta["gain_window_dB"] - float(table["gain_eq_dB"][i])) < 0.05, (a, f)
        assert abs(meta["gain_steady_state_dB"] - float(table["gain_steady_dB"][i])) < 0.05, (a, f)


def test_stepped_sweeps_are_recorded_as_in_results(paper, reference, recording):
    _, chunks = recording
    rows = np.load(reference / "results" / "stepped_sweep_traces.npy")
    for i, a in enumerate(paper.experiment.torque_amplitudes_Nm):
        for d, direction in enumerate(SWEEP_DIRECTIONS):
            lane = rows[rows[:, 0] == 2 * i + d]
            _, values = _series(chunks, stepped_path(a, direction), "tau_hb", list(SIGNALS))
            np.testing.assert_allclose(values, lane[:, 1 + SWEEP_TRACE_COLUMNS.index("tau_hb_Nm")], rtol=1e-6)
            # the input frequency, a row where it changes: the same step function of time
            batches = chunks[f"{stepped_path(a, direction)}/freq_Hz"]
            t_steps = np.array(_column(batches, "sim_time"), dtype=float) * 1e-9
            f_steps = np.array([r[0] for r in _column(batches, "scalars") if r is not None])
            order = np.argsort(t_steps, kind="stable")
            t_lane = lane[:, 1 + SWEEP_TRACE_COLUMNS.index("t_s")]
            # the last change at or before each sample
            at = np.searchsorted(t_steps[order], t_lane * (1 + 1e-9), side="right") - 1
            np.testing.assert_allclose(f_steps[order][at], lane[:, 1 + SWEEP_TRACE_COLUMNS.index("freq_Hz")], rtol=1e-6)
    assert "/nfr" in chunks


def test_steady_state_branches_are_recorded_as_in_results(paper, reference, recording):
    # every family's branch at every amplitude: its points, split into runs of one stability
    # (stable in the family's colour, unstable grey)
    _, chunks = recording
    br = read_columns(reference / "results" / "nfr_branches.csv")
    asym = read_columns(reference / "results" / "asymmetric.csv")
    for family, table, path in (
        ("symmetric", {k: v[br["method"] == "multiharmonic"] for k, v in br.items()}, steady_state_path),
        ("asymmetric", asym, steady_state_path),
    ):
        for a in paper.experiment.torque_amplitudes_Nm:
            on = table["amplitude_Nm"] == a
            if not on.any():
                continue
            batches = chunks[path(family, a)]
            strips = _column(batches, "LineStrips3D:strips")[0]
            colours = _column(batches, "LineStrips3D:colors")[0]
            expected = np.stack([table["freq_Hz"][on], np.full(on.sum(), a), table["gain_dB"][on]], axis=-1)
            np.testing.assert_allclose(
                np.unique(np.concatenate([np.array(s_) for s_ in strips]), axis=0),
                np.unique(expected.astype(np.float32), axis=0),
                rtol=1e-6,
            )
            stable = table["stable"][on] == "true"
            for s_, c in zip(strips, colours):
                at = [
                    int(np.argmin(np.abs(table["freq_Hz"][on] - p[0]) + np.abs(table["gain_dB"][on] - p[2])))
                    for p in s_[1:-1]
                ]
                if at:
                    assert set(stable[at]) == {c == FAMILY_COLOURS[family]}, (family, a)
    assert f"{STEADY}/bifurcations" in chunks and f"{STEADY}/from_rest" in chunks and f"{STEADY}_legend" in chunks


def test_blueprint_is_sent(recording):
    reader, _ = recording
    assert reader.blueprints(), "no blueprint in the recording"


def test_recording_is_deterministic_in_content(small, tmp_path):
    params, out = small
    results = tmp_path / "results"
    results.mkdir()
    for name in READS:
        (results / name).write_bytes((out / "results" / name).read_bytes())
    subprocess.run(
        [str(REPO / ".venv" / "bin" / "python"), "-m", "pipeline.stages.recording", str(params), str(results)],
        cwd=REPO,
        check=True,
        capture_output=True,
    )
    proc = subprocess.run(
        [str(RERUN), "rrd", "compare", "--unordered", str(results / "traces.rrd"), str(out / "results" / "traces.rrd")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_a_stiff_light_actuator_keeps_the_recording_within_its_budget(paper):
    # J_act / 400: natural frequencies 20 x higher, far above the sweep range;
    # at SAMPLES_PER_FASTEST_CYCLE per fastest cycle most cases would need 20 x more samples
    import dataclasses

    from pipeline.stages.recording import SAMPLE_BUDGET, samples_per_period

    exp = paper.experiment
    freqs = sweep_frequencies_hz(exp, max(exp.sweep_freq_steps_Hz))
    A, F = np.repeat(exp.torque_amplitudes_Nm, freqs.size), np.tile(freqs, len(exp.torque_amplitudes_Nm))

    def worst(params):
        spp = samples_per_period(params, A, F)
        return sum((spp[m] * F).sum() for m in spp) * exp.settle_max_time_s, spp

    paper_worst, paper_spp = worst(paper)
    assert paper_worst <= SAMPLE_BUDGET  # the paper's actuator is sampled at the full rate
    theta = np.linspace(0.0, paper.nsee.peak_deflection, 20001)
    f_nat = np.sqrt(np.max(np.gradient(paper.nsee.torque(theta), theta)) / paper.actuator.J_act) / (2 * np.pi)
    assert np.all(paper_spp["physical"] >= np.maximum(SAMPLES_PER_INPUT_PERIOD, SAMPLES_PER_FASTEST_CYCLE * f_nat / F))
    light = dataclasses.replace(paper, actuator=dataclasses.replace(paper.actuator, J_act=paper.actuator.J_act / 400))
    light_worst, light_spp = worst(light)
    # within the budget, up to the floor of SAMPLES_PER_INPUT_PERIOD per input period and rounding up
    floor = 2 * (SAMPLES_PER_INPUT_PERIOD + 1) * F.sum() * exp.settle_max_time_s
    assert light_worst <= SAMPLE_BUDGET + floor
    assert light_worst < 0.2 * 20 * paper_worst  # the full rate would need about 20 x the paper's
    assert all(np.all(s >= SAMPLES_PER_INPUT_PERIOD) for s in light_spp.values())
