"""Stage: the NSEE's operating point at each input torque amplitude, and the design chart.

``operating_points.csv``: for every A_tau of the params file: the deflection amplitude A from the
inversion of eq. (nr) under both torque laws, the describing-function
stiffness N_tau(A) (eq. df, and the numerical DF of the exact law), the
static secant and tangent stiffness, and the saturation frequency each of
them gives through eq. (wsat). The secant column checks the paper's design
claim of "more than 15 Hz at +-15 Nm" (Sec. IV-A).

``design_chart.csv``, beyond the paper: over torque amplitudes up to the
largest of the params file, for each stiffness k below, the saturation
frequency sqrt(k / J_act) / (2 pi) of eq. (wsat) (``*_sat_freq_Hz``) and the
0 dB crossing of the linear response eq. (seatf) with that k
(``*_zero_db_Hz``, with a ``*_zero_db_status``: "found", or
"below_throughout" where the gain never rises to 0 dB); the second is what
compares with a 0 dB crossing of the physical model (Table II, the
steady-state bandwidths). The stiffnesses:

- the paper's DF model: k = N_tau(A) of eq. (df), A from eq. (nr);
- the exact law's DF: k = its numerical DF at the exact A;
- the secant of the exact law, k = A_tau / theta(A_tau) (the paper's design
  rule, eqs. kdes and tns);
- the linear spring that reaches the largest torque amplitude at the same
  largest deflection (eq. kdes with tau_max and theta_max): one k for all.
"""

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque, describing_function, df_stiffness
from pipeline.model.linear_sea_relations import design_stiffness, saturation_frequency, zero_db_frequency
from pipeline.model.result_names import PAPER_DF

WRITES = {
    "operating_points.csv": "per torque amplitude A_tau: the DF amplitude A from eq. (22) under the Maclaurin and exact laws, N_tau(A) (eq. (20) and the numerical DF of eq. (8)), secant and tangent stiffness, the saturation frequency of each (eq. (4)), and the spring length and force there (eqs. (6), (7), `spring_length_m`, `spring_force_N`, for Fig. 2)",
    "design_chart.csv": "against torque amplitude, for the paper's DF, the exact law's DF, the secant of eq. (8) and the linear spring of eq. (5): the saturation frequency (eq. (4), `*_sat_freq_Hz`) and the 0 dB crossing of eq. (3) with that stiffness (`*_zero_db_Hz`, with `*_zero_db_status`: `found` or `below_throughout`), the one that compares with a 0 dB crossing",
}
READS = ()


def operating_points(params):
    """The columns of operating_points.csv, one row per torque amplitude of the params file."""
    nsee, J = params.nsee, params.actuator.J_act
    A_tau = np.array(params.experiment.torque_amplitudes_Nm)
    A_mac = amplitude_from_torque(nsee.law("maclaurin"), A_tau)
    A_exact = amplitude_from_torque(nsee.law("exact"), A_tau)
    N_mac = describing_function(nsee, A_mac, "maclaurin")
    N_exact = describing_function(nsee, A_exact, "exact")
    k_secant = design_stiffness(A_tau, A_exact)  # eq. (kdes) at A_tau
    k_tangent = nsee.stiffness(A_exact)
    hz = 1 / (2 * np.pi)
    columns = {
        "amplitude_Nm": A_tau,
        "A_maclaurin_rad": A_mac,
        "A_exact_rad": A_exact,
        "N_maclaurin_Nm_per_rad": N_mac,
        "N_exact_Nm_per_rad": N_exact,
        "secant_stiffness_Nm_per_rad": k_secant,
        "tangent_stiffness_Nm_per_rad": k_tangent,
        "df_maclaurin_sat_freq_Hz": saturation_frequency(N_mac, J) * hz,
        "df_exact_sat_freq_Hz": saturation_frequency(N_exact, J) * hz,
        "secant_sat_freq_Hz": saturation_frequency(k_secant, J) * hz,
        "tangent_sat_freq_Hz": saturation_frequency(k_tangent, J) * hz,
        "spring_length_m": nsee.spring_length(A_exact),  # eq. (ls) at A, for Fig. nsee
        "spring_force_N": nsee.spring_force(A_exact),  # eq. (Fs)
    }
    return columns


CHART_POINTS = 120


def design_chart(params):
    """The design chart's columns: per torque amplitude, each stiffness's saturation frequency and 0 dB crossing."""
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    tau_max = max(params.experiment.torque_amplitudes_Nm)
    tau = np.linspace(0.0, tau_max, CHART_POINTS + 1)[1:]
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
    return columns


def build(params):
    return {
        "operating_points.csv": stage.csv_text(operating_points(params)),
        "design_chart.csv": stage.csv_text(design_chart(params)),
    }


if __name__ == "__main__":
    stage.main(build)
