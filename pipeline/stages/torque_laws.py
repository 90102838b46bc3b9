"""Stage: the NSEE's two torque laws and their DFs, tabulated over deflection.

Fig. nseechara: torque and stiffness of the exact law (eqs. tns, kns) and of
the Maclaurin law (eq. mac and its derivative) over the design range
[0, theta_d], theta_d the exact deflection at the largest torque amplitude
of the params file, so that it follows the actuator being studied.

Beyond the paper (beyond:dfaccuracy): how well eq. (mac) and its DF stand
in for the exact law. Over deflections theta (and DF amplitudes A) from 0
to the NSEE's torque peak, the exact torque against the Maclaurin law, and
the exact law's numerical DF against the closed form of eq. (df), each
with its relative error; ``in_design_range`` marks theta <= theta_d. The
steady-state resonance reaches well beyond the design range
(results/nfr_branches.csv).
"""

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque, describing_function

WRITES = {
    "nseechara.csv": "torque and stiffness of the exact (eqs. (8), (9)) and Maclaurin (eq. (10)) laws over the design range, for Fig. 5",
    "dfaccuracy.csv": "eq. (10) against eq. (8) over theta, and eq. (20) against the exact law's DF over A, with relative errors, up to the torque peak",
}
READS = ()

DESIGN_RANGE_POINTS = 201
TO_PEAK_POINTS = 401


def design_range(params):
    """theta_d [rad]: the exact law's deflection at the largest torque amplitude of the params file."""
    return float(amplitude_from_torque(params.nsee.law("exact"), max(params.experiment.torque_amplitudes_Nm)))


def design_range_table(nsee, theta_d):
    """Both laws' torque and stiffness on [0, theta_d] (Fig. nseechara)."""
    theta = np.linspace(0.0, theta_d, DESIGN_RANGE_POINTS)
    return {
        "theta_rad": theta,
        "tau_exact_Nm": nsee.torque(theta),
        "tau_maclaurin_Nm": nsee.torque_maclaurin(theta),
        "k_exact_Nm_per_rad": nsee.stiffness(theta),
        "k_maclaurin_Nm_per_rad": nsee.stiffness_maclaurin(theta),
    }


def accuracy_table(nsee, theta_d):
    """Eq. (mac) against eq. (tns) and eq. (df) against the exact DF, up to the torque peak."""
    x = np.linspace(0.0, nsee.peak_deflection, TO_PEAK_POINTS)[1:]  # both laws and DFs vanish at 0
    tau_exact, tau_mac = nsee.torque(x), nsee.torque_maclaurin(x)
    N_exact, N_mac = describing_function(nsee, x, "exact"), describing_function(nsee, x, "maclaurin")
    return {
        "x_rad": x,
        "in_design_range": np.where(x <= theta_d, "true", "false"),
        "tau_exact_Nm": tau_exact,
        "tau_maclaurin_Nm": tau_mac,
        "law_rel_error": tau_mac / tau_exact - 1,
        "N_exact_Nm_per_rad": N_exact,
        "N_maclaurin_Nm_per_rad": N_mac,
        "df_rel_error": N_mac / N_exact - 1,
    }


def build(params):
    theta_d = design_range(params)
    return {
        "nseechara.csv": stage.csv_text(design_range_table(params.nsee, theta_d)),
        "dfaccuracy.csv": stage.csv_text(accuracy_table(params.nsee, theta_d)),
    }


if __name__ == "__main__":
    stage.main(build)
