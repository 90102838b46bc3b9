"""Benchmark: the vectorised pipeline against per-case scalar loops.

``make bench`` runs this. It times, over the same cases:
- the batched amplitude inversion (eq. nr) against scipy's brentq per case;
- the batched numerical describing function against scipy's quad per case;
- the full frequency sweep (physical and the paper's DF model, every params
  amplitude, the finest sweep grid, both gain definitions from one run)
  with the compiled integrator, its steady states shot by Newton, and the
  DF closed form, against waiting for the steady states (the previous
  algorithm) and against solve_ivp (DOP853, rtol 1e-9) per case, run as
  long as waiting ran, on a random sample of SWEEP_SAMPLE of those cases;
- each algorithm a stage's speed now rests on against the one it replaced,
  in the same process: the sweep's DF cases in closed form against RK4,
  the compiled RK4 loop against numpy's batched RK4 on the stepped sweeps'
  lanes, the Floquet multipliers' Hill equation likewise, the bifurcation
  check's shooting by the Fortran DOP853 against solve_ivp's, the balances'
  compiled AFT residual and DF trapezoid against numpy's, the
  continuation's harmonic-count rule and the DF balance's root starts
  against the rules they replaced; at large H
  (the orbit families'), the residual's sums by FFT against the direct
  sums and theta(t) by inverse FFT against the basis product; the
  controller's stability margins from its crossover polynomials against
  python-control's; a figure's PNG rendered from its PDF against the
  figure drawn again by Agg;
- a stage's start-up and run through the fork server against a fresh
  interpreter (pipeline/build/fork_server.py);
- a study's throughput on Dask, actuators per core-second at one worker and
  at two, and the projected wall time of a study of 10^4 actuators;
and prints one line each, with the measured ratio and the largest
difference. It asserts nothing about speed: it measures.
"""

import functools
import sys
import time
from dataclasses import replace

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from pipeline.build.stage import parse_args
from pipeline.model import describing_function
from pipeline.model.describing_function import amplitude_from_torque, describing_function_numeric, df_stiffness
from pipeline.model.params import load_or_exit, sweep_frequencies_hz
from pipeline.model.result_names import DF_STIFFNESS, INVERSIONS, PAPER_DF
from pipeline.solvers import (
    branch_continuation,
    first_harmonic,
    floquet,
    harmonic_balance,
    oracles,
    orbit_measures,
    shooting,
)
from pipeline.solvers.rk4 import rk4_step
from pipeline.solvers.simulate import fastest_natural_frequency, simulate, steps_per_period

BATCH = 20000  # cases in the batched call
LOOP = 400  # cases in the scalar reference loop (a subset of the batch)
SWEEP_SAMPLE = 40  # sweep cases re-solved one at a time with solve_ivp
KERNEL_PERIODS = 20  # periods of each stepped-sweep lane in the integrator comparison


def _time(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _report(name, batch_s, loop_s, diff, unit):
    per_batch, per_loop = batch_s / BATCH, loop_s / LOOP
    print(
        f"{name}: {BATCH} cases batched in {batch_s:.3f} s ({per_batch * 1e6:.2f} us/case); {LOOP} cases looped in {loop_s:.3f} s ({per_loop * 1e6:.1f} us/case); speed-up per case {per_loop / per_batch:.0f}x; largest difference {diff:.2e} {unit}"
    )


def main(argv=None):
    params = load_or_exit(argv_params(argv))
    law = params.nsee.law("exact")
    rng = np.random.default_rng(0)
    A_tau = rng.uniform(0.01, 1.0, BATCH) * max(params.experiment.torque_amplitudes_Nm)
    sample = A_tau[:LOOP]

    theta, batch_s = _time(lambda: amplitude_from_torque(law, A_tau))
    ref, loop_s = _time(
        lambda: np.array([brentq(lambda x, a=a: law.torque(x) - a, 0.0, law.theta_max, xtol=1e-15) for a in sample])
    )
    _report("amplitude inversion (eq. nr)", batch_s, loop_s, np.max(np.abs(theta[:LOOP] - ref)), "rad")

    N, batch_s = _time(lambda: describing_function_numeric(law.torque, theta))

    def quad_df(a):
        return (
            2 / (np.pi * a) * quad(lambda p: law.torque(a * np.sin(p)) * np.sin(p), 0, np.pi, epsabs=0, epsrel=1e-13)[0]
        )

    ref, loop_s = _time(lambda: np.array([quad_df(a) for a in theta[:LOOP]]))
    _report("numerical DF of eq. (tns)", batch_s, loop_s, np.max(np.abs(N[:LOOP] / ref - 1)), "relative")
    # the compiled kernels load (or, on a fresh clone, compile) once per process: not part of any line below
    _, load_s = _time(
        lambda: simulate(params.nsee, params.actuator, np.ones(1), np.full(1, 60.0), None, 1e-6, 0.2, physical=True)
    )
    print(f"compiled kernels (pipeline.solvers.simulation_kernel): loaded in {load_s:.2f} s, once per process")
    bench_sweep(params, rng)
    bench_df_closed_form(params)
    bench_kernel(params)
    bench_floquet(params)
    bench_shooting(params)
    bench_balances(params)
    bench_continuation(params)
    bench_large_balances(params, rng)
    bench_png()
    bench_margins(params)
    bench_stage_start(argv_params(argv))
    bench_drive(params)
    bench_study(argv_params(argv))
    return 0


STUDY_ACTUATORS = 8  # per run of the study bench: 4 per worker at 2 workers
STUDY_PROJECTED = 10**4  # actuators of the projected study


def bench_study(params_path):
    """A study's throughput on Dask (pipeline.tools.study): actuators per core-second at 1 and 2 workers, projected."""
    import io
    import tempfile
    from pathlib import Path

    from pipeline.model.params import load
    from pipeline.tools import study, study_file

    base = load(params_path)
    top = max(base.experiment.torque_amplitudes_Nm)
    k = base.nsee.k_s / 1e3
    text = (
        f'[study]\nbase = "{Path(params_path).resolve()}"\nkind = "grid"\n[set.experiment]\ntorque_amplitudes_Nm = [{top!r}]\n'
        f"[vary.nsee]\nk_s_N_per_mm = {{ low = {0.95 * k!r}, high = {1.05 * k!r}, points = {STUDY_ACTUATORS - 1} }}\n"
    )
    rates = {}
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bench_study.toml"
        path.write_text(text)
        s = study_file.load(path)
        for workers in (1, 2):
            (client, cluster), start_s = _time(lambda w=workers: study._client(None, w))
            last = []
            try:
                # from the first task to the last row: not the report after it, which one process writes
                started = time.perf_counter()
                summary = study.run(
                    s,
                    Path(folder) / f"out{workers}",
                    client=client,
                    progress_stream=io.StringIO(),
                    on_row=lambda row: last.append(time.perf_counter()),
                )
                run_s = last[-1] - started
            finally:
                client.close()
                cluster.close()
            rates[workers] = len(s.values) / (run_s * workers)
            print(
                f"study (pipeline.tools.study): {len(s.values)} actuators of {Path(params_path).name} at +-{top:g} N m on {workers} worker(s) in {run_s:.1f} s "
                f"(cluster started in {start_s:.1f} s; {summary['core_seconds']:.1f} s inside the actuators): {rates[workers]:.3f} actuators per core-second"
            )
    per_core = rates[2]
    print(
        f"study: actuators per core-second, 2 workers against 1: {rates[2] / rates[1]:.2f}; projected {STUDY_PROJECTED} actuators "
        f"{STUDY_PROJECTED / (per_core * 2) / 3600:.2f} h on 2 cores, {STUDY_PROJECTED / (per_core * 64) / 60:.1f} min on 64 (at the 2-worker rate per core)"
    )


def bench_drive(params):
    """What the drive behind the spring adds to a build: the deliverable-torque stage, and the controller with and without limits."""
    from dataclasses import replace
    from pathlib import Path

    from pipeline.model.params import load
    from pipeline.stages import controller, deliverable_torque

    freqs = deliverable_torque.sweep_frequencies_hz(params.experiment, params.experiment.stepped_sweep_step_Hz).size
    _, deliver_s = _time(lambda: deliverable_torque.build(params))
    example = Path(__file__).resolve().parents[2] / "params" / "ak80_6.toml"
    limited = replace(params, motor=params.motor or load(example).motor)  # the example drive, where the file has none
    unlimited = replace(params, motor=None)
    _, free_s = _time(lambda: controller.build(unlimited))
    _, limited_s = _time(lambda: controller.build(limited))
    print(
        f"the drive (pipeline.stages.deliverable_torque): {freqs} amplitude arcs and their figures in {deliver_s:.2f} s ({deliver_s / freqs * 1e3:.0f} ms a frequency), a stage of its own in every build;"
        f" pipeline.stages.controller within the drive's limits {limited_s:.2f} s against {free_s:.2f} s unlimited ({limited_s / free_s:.2f}x)"
    )


def _line(stage, what, ours_s, n_ours, ref, ref_s, n_ref, diff, unit):
    """One stage's line: our time, the reference's, the ratio per case and the largest difference."""
    ratio = (ref_s / n_ref) / (ours_s / n_ours)
    speed_up = f"{ratio:.0f}x" if ratio >= 10 else f"{ratio:.2f}x"  # a rule's few-fold gain keeps its digits
    print(
        f"{stage}: {what}: {n_ours} cases in {ours_s:.3f} s; {ref} on {n_ref} in {ref_s:.3f} s; speed-up per case {speed_up}; largest difference {diff:.2e} {unit}"
    )


def _sweep_cases(params, variants):
    """(A_tau, omega, N) of the sweep stage's cases of the given DF variants (stiffness, inversion), finest grid."""
    exp = params.experiment
    amps = np.array(exp.torque_amplitudes_Nm)
    freqs = sweep_frequencies_hz(exp, min(exp.sweep_freq_steps_Hz))
    A_tau = np.tile(np.repeat(amps, freqs.size), len(variants))
    omega = 2 * np.pi * np.tile(np.tile(freqs, amps.size), len(variants))
    N = np.concatenate([np.repeat(df_stiffness(params.nsee, amps, *v), freqs.size) for v in variants])
    return A_tau, omega, N


def bench_df_closed_form(params):
    """The sweep's DF cases in closed form (pipeline.solvers.linear_response) against RK4 (the algorithm it replaced)."""
    exp = params.experiment
    A_tau, omega, N = _sweep_cases(params, [(s, i) for s in DF_STIFFNESS for i in INVERSIONS])
    run = functools.partial(
        simulate, params.nsee, params.actuator, A_tau, omega, N, exp.settle_rtol, exp.settle_max_time_s, physical=False
    )
    ours, ours_s = _time(run)
    ref, ref_s = _time(lambda: run(samples_per_period=1))  # with traces: the compiled RK4 of every case
    diff = max(
        np.max(np.abs(20 * np.log10(getattr(ours, g) / getattr(ref, g)))) for g in ("gain_window", "gain_steady")
    )
    _line(
        "sweep", "DF model in closed form", ours_s, A_tau.size, "RK4 (compiled kernel)", ref_s, A_tau.size, diff, "dB"
    )


def bench_kernel(params):
    """The compiled RK4 loop (pipeline.solvers.simulation_kernel) against numpy's batched RK4 (rk4.rk4_step) on the stepped sweeps' workload."""
    exp = params.experiment
    amps = np.repeat(np.array(exp.torque_amplitudes_Nm, dtype=float), 2)  # the sweep lanes: each amplitude up and down
    omega = 2 * np.pi * np.linspace(exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz, amps.size)
    periods = KERNEL_PERIODS
    # a never-met tolerance: every lane runs exactly to its time limit, KERNEL_PERIODS periods
    ours, ours_s = _time(
        lambda: simulate(
            params.nsee,
            params.actuator,
            amps,
            omega,
            None,
            0.0,
            (periods - 0.5) * 2 * np.pi / omega,
            physical=True,
            samples_per_period=1,
        )
    )
    M = ours.steps_per_period

    (theta, v), ref_s = _time(lambda: oracles.rk4_fixed_steps(params.nsee, params.actuator, amps, omega, M, periods))
    diff = max(np.max(np.abs(ours.theta_end - theta)), np.max(np.abs(ours.v_end - v)) / np.max(np.abs(v)))
    _line(
        "stepped sweeps",
        f"RK4 of {amps.size} lanes over {periods} periods",
        ours_s,
        amps.size,
        "numpy's batched RK4 (the previous algorithm)",
        ref_s,
        amps.size,
        diff,
        "rad (state, relative for theta')",
    )


def bench_floquet(params):
    """The Floquet multipliers' Hill equation compiled (pipeline.solvers.simulation_kernel) against numpy's batched RK4 of it."""
    J, D = params.actuator.J_act, params.actuator.D_act
    amplitude = max(params.experiment.torque_amplitudes_Nm)
    b = branch_continuation.branch(
        params.nsee,
        J,
        D,
        amplitude,
        2 * np.pi * params.experiment.sweep_freq_min_Hz,
        2 * np.pi * params.experiment.sweep_freq_max_Hz,
    )
    X, omega = b.coefficients, b.omega
    ours, ours_s = _time(lambda: floquet.floquet_multipliers(b.problem, X, omega))

    def numpy_hill():
        M = steps_per_period(omega, fastest_natural_frequency(params.nsee, J))
        M = 2 ** np.ceil(np.log2(M)).astype(int)
        mu = np.empty((omega.size, 2), dtype=complex)
        for m in np.unique(M):
            sel = np.flatnonzero(M == m)
            k = params.nsee.stiffness(harmonic_balance.time_samples(b.problem, X[sel], 2 * m))
            k = np.concatenate([k, k[:, :1]], axis=1)
            h = 2 * np.pi / omega[sel] / m
            d, v = np.array([np.ones(sel.size), np.zeros(sel.size)]), np.array([np.zeros(sel.size), np.ones(sel.size)])
            for n in range(m):
                stiffness = {0.0: k[:, 2 * n], 0.5: k[:, 2 * n + 1], 1.0: k[:, 2 * n + 2]}
                (d, v), _ = rk4_step(lambda s, dd, vv, st=stiffness: (vv, -(D * vv + st[s] * dd) / J), (d, v), h)
            mu[sel] = np.linalg.eigvals(
                np.stack([np.stack([d[0], d[1]], axis=-1), np.stack([v[0], v[1]], axis=-1)], axis=1)
            )
        return mu

    ref, ref_s = _time(numpy_hill)
    diff = np.max(np.abs(np.sort_complex(ours) - np.sort_complex(ref)))
    _line(
        "harmonic-balance branches",
        f"Floquet multipliers of the +-{amplitude:g} N m branch",
        ours_s,
        omega.size,
        "numpy's batched RK4 of Hill's equation (the previous algorithm)",
        ref_s,
        omega.size,
        diff,
        "",
    )


def bench_shooting(params):
    """The bifurcation check's shooting (pipeline.solvers.shooting: Hairer's DOP853, its loop in Fortran) against solve_ivp's DOP853 (the previous code)."""
    J, D = params.actuator.J_act, params.actuator.D_act
    amplitude = max(params.experiment.torque_amplitudes_Nm)
    b = branch_continuation.branch(
        params.nsee,
        J,
        D,
        amplitude,
        2 * np.pi * params.experiment.sweep_freq_min_Hz,
        2 * np.pi * params.experiment.sweep_freq_max_Hz,
    )
    pick = np.unique(np.linspace(0, b.omega.size - 1, 20).astype(int))
    starts = [
        (float(t[0]), float(v[0]), b.omega[i])
        for i in pick
        for t, v in [orbit_measures.initial_state(b.problem, b.coefficients[i : i + 1], b.omega[i : i + 1])]
    ]

    def shoot_all():
        return [shooting.monodromy(params.nsee, J, D, amplitude, w, t, v)[0] for t, v, w in starts]

    ours, ours_s = _time(shoot_all)
    saved, shooting.MAX_STEPS = shooting.MAX_STEPS, 1  # the Fortran loop gives up at once: solve_ivp's DOP853 answers
    try:
        ref, ref_s = _time(shoot_all)
    finally:
        shooting.MAX_STEPS = saved
    diff = max(np.abs(a - c).max() for a, c in zip(ours, ref))
    _line(
        "bifurcations",
        f"shooting's monodromy on {len(starts)} orbits of the +-{amplitude:g} N m branch, DOP853 in Fortran (scipy.integrate.ode)",
        ours_s,
        len(starts),
        "solve_ivp's DOP853 (the previous code)",
        ref_s,
        len(starts),
        diff,
        "",
    )


def bench_balances(params):
    """The balances' compiled loops (pipeline.solvers.balance_kernel) against the numpy versions they replaced, on the +-A_max branch's orbits."""
    J, D = params.actuator.J_act, params.actuator.D_act
    amplitude = max(params.experiment.torque_amplitudes_Nm)
    b = branch_continuation.branch(
        params.nsee,
        J,
        D,
        amplitude,
        2 * np.pi * params.experiment.sweep_freq_min_Hz,
        2 * np.pi * params.experiment.sweep_freq_max_Hz,
    )
    points = [
        (replace(b.problem, harmonics=int(h)), x[: 2 * h], w) for h, x, w in zip(b.harmonics, b.coefficients, b.omega)
    ]
    ours, ours_s = _time(lambda: [harmonic_balance.residual(p, x, w) for p, x, w in points])
    ref, ref_s = _time(lambda: [harmonic_balance.residual_numpy(p, x, w) for p, x, w in points])
    diff = max(np.max(np.abs(a[1] - c[1])) / np.max(np.abs(c[1])) for a, c in zip(ours, ref))
    _line(
        "harmonic-balance branches",
        "AFT residual and Jacobian, compiled",
        ours_s,
        len(points),
        "numpy's AFT (the previous code)",
        ref_s,
        len(points),
        diff,
        "relative",
    )
    law = describing_function.df_law(params.nsee, "exact")
    A = np.geomspace(1e-3, 1.0, BATCH // 10) * law.A_max
    torque = params.nsee.law("exact")
    N, ours_s = _time(lambda: [law.N(A[i : i + 8]) for i in range(0, A.size, 8)])  # the root finders' small batches
    ref, ref_s = _time(lambda: [describing_function_numeric(torque.torque, A[i : i + 8]) for i in range(0, A.size, 8)])
    diff = np.max(np.abs(np.concatenate(N) / np.concatenate(ref) - 1))
    _line(
        "harmonic-balance branches",
        "exact law's DF by the trapezoid, compiled, in batches of 8",
        ours_s,
        A.size,
        "numpy's trapezoid (the previous code)",
        ref_s,
        A.size,
        diff,
        "relative",
    )


def _branch_difference(ours, ref):
    """The largest frequency difference [Hz] between two lists of branches, point for point; inf where their points or H differ."""
    same = all(a.omega.shape == b.omega.shape and np.array_equal(a.harmonics, b.harmonics) for a, b in zip(ours, ref))
    return max(float(np.max(np.abs(a.omega - b.omega))) for a, b in zip(ours, ref)) / (2 * np.pi) if same else np.inf


def bench_continuation(params):
    """The continuation's rules against the ones they replaced, on the +-A_max branch: where H may fall, and where each DF-balance root starts."""
    J, D = params.actuator.J_act, params.actuator.D_act
    amplitude = max(params.experiment.torque_amplitudes_Nm)
    band = (2 * np.pi * params.experiment.sweep_freq_min_Hz, 2 * np.pi * params.experiment.sweep_freq_max_Hz)
    branch_continuation.branch(params.nsee, J, D, amplitude, *band)  # its kernels loaded: not timed
    ours, ours_s = _time(lambda: branch_continuation.branch(params.nsee, J, D, amplitude, *band))
    saved, branch_continuation.DROP_MARGIN = branch_continuation.DROP_MARGIN, np.inf
    try:
        ref, ref_s = _time(lambda: branch_continuation.branch(params.nsee, J, D, amplitude, *band))
    finally:
        branch_continuation.DROP_MARGIN = saved
    _line(
        "harmonic-balance branches",
        f"the +-{amplitude:g} N m branch, H falling only where the harmonic it drops allows",
        ours_s,
        ours.omega.size,
        "every fall tried (the previous rule)",
        ref_s,
        ref.omega.size,
        _branch_difference([ours], [ref]),
        "Hz",
    )
    amplitudes = params.experiment.torque_amplitudes_Nm

    def every_branch():
        return [branch_continuation.branch(params.nsee, J, D, a, *band) for a in amplitudes]

    ours, ours_s = _time(every_branch)
    compiled = branch_continuation.Arc.correct
    branch_continuation.Arc.correct = branch_continuation.Arc.correct_numpy
    try:
        ref, ref_s = _time(every_branch)
    finally:
        branch_continuation.Arc.correct = compiled
    n_ours, n_ref = sum(b.omega.size for b in ours), sum(b.omega.size for b in ref)
    _line(
        "harmonic-balance branches",
        f"the {len(amplitudes)} amplitudes' branches, the corrector compiled",
        ours_s,
        n_ours,
        "arclength.correct in numpy steps (the previous code)",
        ref_s,
        n_ref,
        _branch_difference(ours, ref),
        "Hz",
    )
    law = describing_function.df_law(params.nsee, "exact")
    first_harmonic.response_curve(law, J, D, amplitude)  # its kernels loaded: not timed
    (curve, folds, _), ours_s = _time(lambda: first_harmonic.response_curve(law, J, D, amplitude))
    along = first_harmonic._amplitudes_along
    first_harmonic._amplitudes_along = lambda law, J, D, A_tau, phi: first_harmonic.amplitude_at_phase(
        law, J, D, A_tau, phi
    )
    try:
        (ref, ref_folds, _), ref_s = _time(lambda: first_harmonic.response_curve(law, J, D, amplitude))
    finally:
        first_harmonic._amplitudes_along = along
    diff = float(np.max(np.abs(curve["A"] / ref["A"] - 1))) if curve["A"].shape == ref["A"].shape else np.inf
    _line(
        "harmonic-balance branches",
        f"the +-{amplitude:g} N m DF balance (exact law), each root started from its neighbours'",
        ours_s,
        curve["A"].size,
        "every root from its bracket (the previous start)",
        ref_s,
        ref["A"].size,
        diff,
        "relative",
    )


def bench_png(runs=5):
    """The figures' PNG: a figure's PDF rendered by PDFium (pipeline.figures.style.png_of_pdf) against the figure drawn again by Agg (the previous code), on four panels of long traces."""
    import io

    from pipeline.figures import style

    rng = np.random.default_rng(5)
    fig = style.figure(4.6)
    t = np.linspace(0.0, 2.0, 4000)
    for k, ax in enumerate(fig.subplots(4, 1)):
        ax.plot(
            t,
            np.sin(2 * np.pi * (k + 1) * t) + 0.05 * rng.standard_normal(t.size),
            label=rf"$\tau_{{hb}}$, case {k + 1}",
        )
        ax.plot(t, np.sin(2 * np.pi * (k + 1) * t), color="0.55", linewidth=0.8)
        ax.set_ylabel("torque [N m]")
    fig.legend(loc="outside upper center", ncol=2)
    style.lay_out(fig)
    pdf = io.BytesIO()
    fig.savefig(pdf, format="pdf", **style.PDF_SAVE)

    def agg():
        out = io.BytesIO()
        fig.savefig(out, format="png", dpi=style.PNG_DPI, pil_kwargs={"compress_level": style.PNG_COMPRESSION})
        return out.getvalue()

    style.png_of_pdf(pdf.getvalue()), agg()  # first uses: not timed
    ours, ours_s = _time(lambda: [style.png_of_pdf(pdf.getvalue()) for _ in range(runs)])
    ref, ref_s = _time(lambda: [agg() for _ in range(runs)])
    style.plt.close(fig)
    _line(
        "figures",
        "a four-panel figure's PNG, its PDF rendered (PDFium)",
        ours_s,
        runs,
        "the figure drawn again by Agg (the previous code)",
        ref_s,
        runs,
        style.block_difference(ours[0], ref[0]),
        "grey levels over 16-pixel blocks",
    )


def bench_large_balances(params, rng):
    """The residual's sums by FFT (from FFT_HARMONICS up) against the direct sums, and the time samples by inverse FFT against the basis product, at large H."""
    J, D = params.actuator.J_act, params.actuator.D_act
    cases = 40
    for harmonics, symmetric in ((128, True), (200, False)):
        p = harmonic_balance.Problem(
            params.nsee, J, D, max(params.experiment.torque_amplitudes_Nm), harmonics, 1.0, 1.0, symmetric=symmetric
        )
        X = rng.normal(size=(cases, 2 * harmonics)) * 0.02 / np.arange(1, 2 * harmonics + 1)
        omega = 2 * np.pi * params.experiment.sweep_freq_min_Hz
        harmonic_balance.residual(p, X[0], omega)  # loaded once (its kernels, its tables): not timed
        ours, ours_s = _time(lambda p=p, X=X: [harmonic_balance.residual(p, x, omega) for x in X])
        direct = functools.partial(harmonic_balance.residual, replace(p))
        saved, harmonic_balance.FFT_HARMONICS = harmonic_balance.FFT_HARMONICS, harmonics + 1
        try:
            direct(X[0], omega)
            ref, ref_s = _time(lambda X=X, direct=direct: [direct(x, omega) for x in X])
        finally:
            harmonic_balance.FFT_HARMONICS = saved
        diff = max(np.max(np.abs(a[1] - c[1])) / np.max(np.abs(c[1])) for a, c in zip(ours, ref))
        kind = "half-wave symmetric" if symmetric else "every order"
        _line(
            "orbit families",
            f"AFT residual and Jacobian by FFT, H = {harmonics} ({kind})",
            ours_s,
            cases,
            "the direct sums (the previous code)",
            ref_s,
            cases,
            diff,
            "relative",
        )
        samples = harmonic_balance.CHECK_OVERSAMPLING * p.samples
        theta, ours_s = _time(lambda p=p, X=X: harmonic_balance.time_samples(p, X, samples))
        E = p.basis(samples)  # built once beforehand: the comparison leaves out the basis the previous code built
        ref, ref_s = _time(lambda X=X, E=E: X @ E.T)
        _line(
            "orbit families",
            f"theta(t) on {samples} samples by inverse FFT, H = {harmonics}",
            ours_s,
            cases,
            "the basis product (the previous code)",
            ref_s,
            cases,
            float(np.max(np.abs(theta - ref))),
            "rad",
        )


def argv_params(argv):
    return parse_args(("PARAMS",), argv, defaults={"PARAMS": "params/paper.toml"}).params


def bench_margins(params):
    """The controller's stability margins from its crossover polynomials (pipeline.stages.controller) against python-control's (the previous algorithm).

    The loops: every gain set of the scheduling grid, each run at every
    stiffness of the grid (the fixed-gain controller's detuning).
    """
    import control

    from pipeline.model.describing_function import scheduling_grid
    from pipeline.solvers import torque_control

    J, D, exp = params.actuator.J_act, params.actuator.D_act, params.experiment
    _, N_grid = scheduling_grid(params.nsee, exp.torque_amplitudes_Nm)
    K = torque_control.pid_gains(N_grid, J, D, 2 * np.pi * exp.control_bandwidth_Hz, exp.control_damping)
    loops = [(N, tuple(float(k[j]) for k in K)) for N in N_grid for j in range(N_grid.size)]

    def theirs(N, gains):
        Kp, Ki, Kd = gains
        gm, pm, *_ = control.stability_margins(control.tf([Kd, Kp, Ki], [1, 0]) * control.tf([N], [J, D, N]))
        return (20 * np.log10(gm) if np.isfinite(gm) else np.inf), (pm if np.isfinite(pm) else np.inf)

    ours, ours_s = _time(lambda: [torque_control.stability_margins(N, J, D, g) for N, g in loops])
    ref, ref_s = _time(lambda: [theirs(N, g) for N, g in loops])
    a, b = np.array(ours), np.array(ref)
    finite = np.isfinite(a)
    # where one found a crossing the other did not, they differ without bound
    diff = np.inf if np.any(finite != np.isfinite(b)) else float(np.max(np.abs(a[finite] - b[finite]), initial=0.0))
    _line(
        "controller",
        "stability margins of the frozen loops",
        ours_s,
        len(loops),
        "python-control's stability_margins (the previous algorithm)",
        ref_s,
        len(loops),
        diff,
        "dB or deg",
    )


def bench_stage_start(params_path, runs=3):
    """A stage run through the fork server (pipeline/build/fork_server.py) against a fresh interpreter (NSEA_FORKSERVER=0), its outputs compared byte for byte."""
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    python = sys.executable
    forkserver = Path(__file__).resolve().parents[1] / "build" / "fork_server.py"
    times, outputs = {}, {}
    # Every run on one core, and a server of its own (a key variable): one
    # that has a core to spare starts a request that comes during its preload
    # at once, from what it has loaded so far, and the first timed runs would
    # then time a server still importing. On one core the untimed first run
    # waits for the whole preload.
    one_core = {min(os.sched_getaffinity(0))}
    with tempfile.TemporaryDirectory() as tmp:
        for mode in ("1", "0"):
            env = dict(os.environ, NSEA_FORKSERVER=mode, PYTHONNSEABENCH=tmp, NSEA_FORKSERVER_IDLE_S="30")
            out = Path(tmp) / mode
            out.mkdir()
            command = [
                python,
                "-I",
                "-S",
                str(forkserver),
                "-m",
                "pipeline.stages.torque_laws",
                str(params_path),
                str(out),
            ]

            def run(command=command, env=env):
                subprocess.run(
                    command,
                    env=env,
                    capture_output=True,
                    check=True,
                    preexec_fn=lambda: os.sched_setaffinity(0, one_core),
                )

            run()  # the server starts (and imports) once: not timed
            _, times[mode] = _time(lambda run=run: [run() for _ in range(runs)])
            outputs[mode] = {f.name: f.read_bytes() for f in sorted(out.iterdir())}
    same = "identical outputs" if outputs["1"] == outputs["0"] else "OUTPUTS DIFFER"
    print(
        f"every stage: start-up and run of pipeline.stages.torque_laws through the fork server (one core): {runs} runs in {times['1']:.2f} s; a fresh interpreter each on {runs} in {times['0']:.2f} s; speed-up per run {times['0'] / times['1']:.1f}x; {same}"
    )


def bench_sweep(params, rng):
    """The full sweep batched, with its steady states shot, against waiting for them and against solve_ivp one case at a time."""
    exp = params.experiment
    A_df, omega_df, N_df = _sweep_cases(params, [PAPER_DF])  # the physical model at the same cases first
    A_tau, omega = np.tile(A_df, 2), np.tile(omega_df, 2)
    N = np.concatenate([np.zeros(N_df.size), N_df])
    physical = np.arange(A_tau.size) < N_df.size
    amplitudes = len(exp.torque_amplitudes_Nm)
    run = functools.partial(
        simulate,
        params.nsee,
        params.actuator,
        A_tau,
        omega,
        N,
        exp.settle_rtol,
        exp.settle_max_time_s,
        physical=physical,
    )
    res, batch_s = _time(lambda: run(shoot=True))
    waited, waited_s = _time(run)
    both = res.settled & waited.settled & (res.steady_periods == waited.steady_periods)
    diff = np.max(np.abs(20 * np.log10(res.gain_steady[both] / waited.gain_steady[both])), initial=0.0)
    _line(
        "frequency sweep",
        f"steady states shot by Newton on the period map ({int(np.sum(res.settled & ~waited.settled))} settled that waiting left unsettled at {exp.settle_max_time_s:g} s)",
        batch_s,
        A_tau.size,
        "waited for (the previous algorithm)",
        waited_s,
        A_tau.size,
        diff,
        "dB on the cases settled both ways",
    )
    sample = rng.choice(A_tau.size, size=SWEEP_SAMPLE, replace=False)

    def reference_gains():
        # solve_ivp from rest for as long as waiting integrated: what a per-case loop would run
        out = []
        for i in sample:
            sol = oracles.solve_case(
                params.nsee,
                params.actuator,
                A_tau[i],
                omega[i],
                None if physical[i] else N[i],
                waited.periods[i],
                rtol=1e-9,
                atol=1e-12,
            )
            out.append(oracles.gains(sol["boundary"], A_tau[i], omega[i], waited.steady_periods[i]))
        return np.array(out)

    ref, loop_s = _time(reference_gains)
    steady = both[sample]  # the steady gain compared where both rules settled on the same period
    diff = max(
        np.max(np.abs(20 * np.log10(res.gain_window[sample] / ref[:, 0]))),
        np.max(np.abs(20 * np.log10(res.gain_steady[sample][steady] / ref[steady, 1])), initial=0.0),
    )
    per_batch, per_loop = batch_s / A_tau.size, loop_s / SWEEP_SAMPLE
    print(
        f"frequency sweep: {A_tau.size} cases ({amplitudes} amplitudes x {A_df.size // amplitudes} frequencies x 2 models) batched in "
        f"{batch_s:.2f} s; solve_ivp DOP853 rtol 1e-9 on {SWEEP_SAMPLE} of them {per_loop:.3f} s/case; "
        f"speed-up per case {per_loop / per_batch:.0f}x; largest gain difference {diff:.2e} dB "
        f"({int(np.sum(~res.settled))} cases unsettled at {exp.settle_max_time_s:g} s)"
    )


if __name__ == "__main__":
    sys.exit(main())
