"""Stage: the saturation frequency against the torque amplitude (design chart).

Beyond the paper. Over torque amplitudes up to the largest of the params
file, the saturation frequency sqrt(k / J_act) / (2 pi) of eq. (wsat) for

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
from pipeline.describing import PAPER_DF, amplitude_from_torque, describing_function, df_stiffness
from pipeline.linear_sea import design_stiffness, saturation_frequency

POINTS = 120


def build(params):
    nsee, J = params.nsee, params.actuator.J_act
    tau_max = max(params.experiment.torque_amplitudes_Nm)
    tau = np.linspace(0.0, tau_max, POINTS + 1)[1:]
    theta = amplitude_from_torque(nsee.law("exact"), tau)
    hz = 1 / (2 * np.pi)
    k_linear = design_stiffness(tau_max, theta[-1])
    columns = {
        "amplitude_Nm": tau,
        "A_exact_rad": theta,
        "df_paper_sat_freq_Hz": saturation_frequency(df_stiffness(nsee, tau, *PAPER_DF), J) * hz,
        "df_exact_sat_freq_Hz": saturation_frequency(describing_function(nsee, theta, "exact"), J) * hz,
        "secant_sat_freq_Hz": saturation_frequency(design_stiffness(tau, theta), J) * hz,
        "linear_spring_sat_freq_Hz": np.full(tau.size, float(saturation_frequency(k_linear, J)) * hz),
        "linear_spring_k_Nm_per_rad": np.full(tau.size, float(k_linear)),
    }
    return {"design_chart.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
