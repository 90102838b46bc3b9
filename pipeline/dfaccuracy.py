"""Stage: how well eq. (mac) and its DF stand in for the exact law.

Beyond the paper. Over deflections theta (and DF amplitudes A) from 0 to the
NSEE's torque peak: the exact torque (eq. tns) against the Maclaurin law
(eq. mac), and the exact law's numerical DF against the closed form of
eq. (df), each with its relative error. ``in_design_range`` marks
theta <= theta_d, the exact deflection at the largest torque amplitude of the
params file (the range of Fig. nseechara); the steady-state resonance
reaches well beyond it (results/nfr_branches.csv).

Writes ``dfaccuracy.csv``.
"""

import numpy as np

from pipeline import stage
from pipeline.describing import amplitude_from_torque, describing_function

POINTS = 401


def build(params):
    nsee = params.nsee
    theta_d = float(amplitude_from_torque(nsee.law("exact"), max(params.experiment.torque_amplitudes_Nm)))
    x = np.linspace(0.0, nsee.peak_deflection, POINTS)[1:]  # both laws and DFs vanish at 0
    tau_exact, tau_mac = nsee.torque(x), nsee.torque_maclaurin(x)
    N_exact, N_mac = describing_function(nsee, x, "exact"), describing_function(nsee, x, "maclaurin")
    columns = {
        "x_rad": x,
        "in_design_range": np.where(x <= theta_d, "true", "false"),
        "tau_exact_Nm": tau_exact,
        "tau_maclaurin_Nm": tau_mac,
        "law_rel_error": tau_mac / tau_exact - 1,
        "N_exact_Nm_per_rad": N_exact,
        "N_maclaurin_Nm_per_rad": N_mac,
        "df_rel_error": N_mac / N_exact - 1,
    }
    return {"dfaccuracy.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
