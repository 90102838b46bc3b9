"""Benchmark: the vectorised model core against per-case scalar loops.

``make bench`` runs this. It times, over the same cases, the batched
amplitude inversion (eq. nr) against scipy's brentq called once per case,
and the batched numerical describing function against scipy's quad called
once per case, and prints the measured ratios and the largest differences.
It asserts nothing about speed: it measures.
"""

import sys
import time

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from pipeline.describing import amplitude_from_torque, describing_function_numeric
from pipeline.params import load_or_exit

BATCH = 20000  # cases in the batched call
LOOP = 400  # cases in the scalar reference loop (a subset of the batch)


def _time(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _report(name, batch_s, loop_s, diff, unit):
    per_batch, per_loop = batch_s / BATCH, loop_s / LOOP
    print(
        f"{name}: {BATCH} cases batched in {batch_s:.3f} s ({per_batch * 1e6:.2f} us/case); "
        f"{LOOP} cases looped in {loop_s:.3f} s ({per_loop * 1e6:.1f} us/case); "
        f"speed-up per case {per_loop / per_batch:.0f}x; largest difference {diff:.2e} {unit}"
    )


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    params = load_or_exit(argv[0] if argv else "params/paper.toml")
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
        return 2 / (np.pi * a) * quad(lambda p: law.torque(a * np.sin(p)) * np.sin(p), 0, np.pi, epsabs=0, epsrel=1e-13)[0]

    ref, loop_s = _time(lambda: np.array([quad_df(a) for a in theta[:LOOP]]))
    _report("numerical DF of eq. (tns)", batch_s, loop_s, np.max(np.abs(N[:LOOP] / ref - 1)), "relative")
    return 0


if __name__ == "__main__":
    sys.exit(main())
