"""Stage: the NSEE's operating point at each input torque amplitude.

For every A_tau of the params file: the deflection amplitude A from the
inversion of eq. (nr) under both torque laws, the describing-function
stiffness N_tau(A) (eq. df, and the numerical DF of the exact law), the
static secant and tangent stiffness, and the saturation frequency each of
them gives through eq. (wsat). The secant column checks the paper's design
claim of "more than 15 Hz at +-15 Nm" (Sec. IV-A).

Writes ``operating_points.csv``.
"""

import numpy as np

from pipeline import stage
from pipeline.describing import amplitude_from_torque, describing_function
from pipeline.linear_sea import design_stiffness, saturation_frequency


def build(params):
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
    return {"operating_points.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
