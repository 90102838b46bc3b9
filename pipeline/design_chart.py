"""Stage: the saturation frequency and the 0 dB crossing against the torque amplitude.

Beyond the paper. Over torque amplitudes up to the largest of the params
file, for each stiffness k below, the saturation frequency
sqrt(k / J_act) / (2 pi) of eq. (4) (``*_sat_freq_Hz``) and the 0 dB
crossing of the linear response eq. (3) with that k (``*_zero_db_Hz``, with
a ``*_zero_db_status``: "found", or "below_throughout" where the gain never
rises to 0 dB); the second is what compares with a 0 dB crossing of the
physical model (Table II, the steady-state bandwidths). The stiffnesses:

- the paper's DF model: k = N_tau(A) of eq. (df), A from eq. (nr);
- the exact law's DF: k = its numerical DF at the exact A;
- the secant of the exact law, k = A_tau / theta(A_tau) (the paper's design
  rule, eqs. kdes and tns);
- the linear spring that reaches the largest torque amplitude at the same
  largest deflection (eq. kdes with tau_max and theta_max): one k for all.

The physical model's bandwidths come from the simulation results
(table2.csv) and the steady-state balances (bandwidth.csv); the figure puts
them beside these.

Writes ``design_chart.csv``.
"""

import numpy as np

from pipeline import stage
from pipeline.describing import amplitude_from_torque, describing_function, df_stiffness
from pipeline.linear_sea import design_stiffness, saturation_frequency, zero_db_frequency
from pipeline.vocabulary import PAPER_DF

POINTS = 120


def build(params):
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    tau_max = max(params.experiment.torque_amplitudes_Nm)
    tau = np.linspace(0.0, tau_max, POINTS + 1)[1:]
    theta = amplitude_from_torque(nsee.law("exact"), tau)
    hz = 1 / (2 * np.pi)
    k_linear = design_stiffness(tau_max, theta[-1])
    k = {
        "df_paper": df_stiffness(nsee, tau, *PAPER_DF),
        "df_exact": describing_function(nsee, theta, "exact"),
        "secant": design_stiffness(tau, theta),
        "linear_spring": np.full(tau.size, float(k_linear)),
    }
    columns = {"amplitude_Nm": tau, "A_exact_rad": theta}
    for name, stiffness in k.items():
        columns[f"{name}_sat_freq_Hz"] = saturation_frequency(stiffness, J) * hz
    for name, stiffness in k.items():
        f0 = zero_db_frequency(stiffness, J, D) * hz
        columns[f"{name}_zero_db_Hz"] = f0
        columns[f"{name}_zero_db_status"] = np.where(np.isfinite(f0), "found", "below_throughout")
    columns["linear_spring_k_Nm_per_rad"] = k["linear_spring"]
    return {"design_chart.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
