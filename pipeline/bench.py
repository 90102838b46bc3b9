"""Benchmark: the vectorised pipeline against per-case scalar loops.

``make bench`` runs this. It times, over the same cases:
- the batched amplitude inversion (eq. nr) against scipy's brentq per case;
- the batched numerical describing function against scipy's quad per case;
- the full frequency sweep (physical and the paper's DF model, every params
  amplitude, the finest sweep grid, both gain definitions from one run)
  with the batched integrator, against solve_ivp (DOP853, rtol 1e-9) per
  case on a random sample of SWEEP_SAMPLE of those cases;
and prints the measured ratios and the largest differences. It asserts
nothing about speed: it measures.
"""

import sys
import time

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from pipeline import reference
from pipeline.describing import amplitude_from_torque, describing_function_numeric, df_stiffness
from pipeline.params import load_or_exit, sweep_frequencies_hz
from pipeline.simulate import simulate
from pipeline.stage import parse_args
from pipeline.vocabulary import PAPER_DF

BATCH = 20000  # cases in the batched call
LOOP = 400  # cases in the scalar reference loop (a subset of the batch)
SWEEP_SAMPLE = 40  # sweep cases re-solved one at a time with solve_ivp


def _time(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _report(name, batch_s, loop_s, diff, unit):
    per_batch, per_loop = batch_s / BATCH, loop_s / LOOP
    print(f"{name}: {BATCH} cases batched in {batch_s:.3f} s ({per_batch * 1e6:.2f} us/case); {LOOP} cases looped in {loop_s:.3f} s ({per_loop * 1e6:.1f} us/case); speed-up per case {per_loop / per_batch:.0f}x; largest difference {diff:.2e} {unit}")


def main(argv=None):
    params = load_or_exit(parse_args(("PARAMS",), argv, defaults={"PARAMS": "params/paper.toml"}).params)
    law = params.nsee.law("exact")
    rng = np.random.default_rng(0)
    A_tau = rng.uniform(0.01, 1.0, BATCH) * max(params.experiment.torque_amplitudes_Nm)
    sample = A_tau[:LOOP]

    theta, batch_s = _time(lambda: amplitude_from_torque(law, A_tau))
    ref, loop_s = _time(lambda: np.array([brentq(lambda x, a=a: law.torque(x) - a, 0.0, law.theta_max, xtol=1e-15) for a in sample]))
    _report("amplitude inversion (eq. nr)", batch_s, loop_s, np.max(np.abs(theta[:LOOP] - ref)), "rad")

    N, batch_s = _time(lambda: describing_function_numeric(law.torque, theta))

    def quad_df(a):
        return 2 / (np.pi * a) * quad(lambda p: law.torque(a * np.sin(p)) * np.sin(p), 0, np.pi, epsabs=0, epsrel=1e-13)[0]

    ref, loop_s = _time(lambda: np.array([quad_df(a) for a in theta[:LOOP]]))
    _report("numerical DF of eq. (tns)", batch_s, loop_s, np.max(np.abs(N[:LOOP] / ref - 1)), "relative")
    bench_sweep(params, rng)
    return 0


def bench_sweep(params, rng):
    """The full sweep batched, against solve_ivp one case at a time."""
    exp = params.experiment
    amps = np.array(exp.torque_amplitudes_Nm)
    freqs = sweep_frequencies_hz(exp, min(exp.sweep_freq_steps_Hz))
    A_tau = np.tile(np.repeat(amps, freqs.size), 2)
    omega = 2 * np.pi * np.tile(np.tile(freqs, amps.size), 2)
    N_df = np.repeat(df_stiffness(params.nsee, amps, *PAPER_DF), freqs.size)
    N = np.concatenate([np.zeros(N_df.size), N_df])
    physical = np.arange(A_tau.size) < N_df.size
    res, batch_s = _time(lambda: simulate(params.nsee, params.actuator, A_tau, omega, N, exp.settle_rtol, exp.settle_max_time_s, physical=physical))
    sample = rng.choice(A_tau.size, size=SWEEP_SAMPLE, replace=False)

    def reference_gains():
        out = []
        for i in sample:
            sol = reference.solve_case(params.nsee, params.actuator, A_tau[i], omega[i], None if physical[i] else N[i], res.periods[i], rtol=1e-9, atol=1e-12)
            out.append(reference.gains(sol["boundary"], A_tau[i], omega[i], res.steady_periods[i]))
        return np.array(out)

    ref, loop_s = _time(reference_gains)
    ours = np.column_stack([res.gain_window[sample], res.gain_steady[sample]])
    diff = np.max(np.abs(20 * np.log10(ours) - 20 * np.log10(ref)))
    per_batch, per_loop = batch_s / A_tau.size, loop_s / SWEEP_SAMPLE
    print(
        f"frequency sweep: {A_tau.size} cases ({amps.size} amplitudes x {freqs.size} frequencies x 2 models) batched in "
        f"{batch_s:.2f} s; solve_ivp DOP853 rtol 1e-9 on {SWEEP_SAMPLE} of them {per_loop:.3f} s/case; "
        f"speed-up per case {per_loop / per_batch:.0f}x; largest gain difference {diff:.2e} dB "
        f"({int(np.sum(~res.settled))} cases unsettled at {exp.settle_max_time_s:g} s)"
    )


if __name__ == "__main__":
    sys.exit(main())
