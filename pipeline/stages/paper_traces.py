"""Stage: time traces of the paper's cases, both models (Figs. phsresult, dfsresult).

Each trace case of the params file (amplitude, frequency), from rest until
its steady state (pipeline.solvers.simulate's settling test), at SAMPLES_PER_PERIOD
samples per input period: t, tau_act, tau_hb, theta, theta-dot, and the
steady state's period in input periods (0 if it did not settle). The DF
model is the paper's: eq. (df) at A from eq. (nr) on the Maclaurin law.

Writes ``phsresult.csv`` (physical model) and ``dfsresult.csv`` (DF model).
"""

import numpy as np

from pipeline.build import stage
from pipeline.solvers.simulate import run_both_models

WRITES = {
    (
        "phsresult.csv",
        "dfsresult.csv",
    ): "the trace cases of the params file from rest to steady state, physical and paper-DF model: t, tau_act, tau_hb, theta, theta-dot",
}
READS = ()

SAMPLES_PER_PERIOD = 100
FIELDS = ("t_s", "tau_act_Nm", "tau_hb_Nm", "theta_rad", "omega_rad_per_s")


def build(params):
    A_tau = np.array([a for a, _ in params.experiment.trace_cases_Nm_Hz])
    f = np.array([fr for _, fr in params.experiment.trace_cases_Nm_Hz])
    res = run_both_models(params, A_tau, f, SAMPLES_PER_PERIOD)
    out = {}
    for name, offset in (("phsresult.csv", 0), ("dfsresult.csv", A_tau.size)):
        cols = {"case": [], "amplitude_Nm": [], "freq_Hz": [], "steady_periods": [], **{k: [] for k in FIELDS}}
        for i in range(A_tau.size):
            trace = res.traces[offset + i]
            size = trace["t_s"].size
            cols["case"].append(np.full(size, i))
            cols["amplitude_Nm"].append(np.full(size, A_tau[i]))
            cols["freq_Hz"].append(np.full(size, f[i]))
            cols["steady_periods"].append(np.full(size, res.steady_periods[offset + i]))
            for k in FIELDS:
                cols[k].append(trace[k])
        out[name] = stage.csv_text({k: np.concatenate(v) for k, v in cols.items()})
    return out


if __name__ == "__main__":
    stage.main(build)
