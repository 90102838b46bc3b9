"""Stage: torque and stiffness of the NSEE over its design range (Fig. nseechara).

The design range is [0, theta_d], theta_d the exact deflection at the
largest torque amplitude of the params file, so it follows the actuator
being studied. Both laws are tabulated: exact (eqs. tns, kns) and
Maclaurin (eq. mac and its derivative).

Writes ``nseechara.csv``.
"""

import numpy as np

from pipeline import stage
from pipeline.describing import amplitude_from_torque

POINTS = 201


def build(params):
    nsee = params.nsee
    theta_d = amplitude_from_torque(nsee.law("exact"), max(params.experiment.torque_amplitudes_Nm))
    theta = np.linspace(0.0, float(theta_d), POINTS)
    columns = {
        "theta_rad": theta,
        "tau_exact_Nm": nsee.torque(theta),
        "tau_maclaurin_Nm": nsee.torque_maclaurin(theta),
        "k_exact_Nm_per_rad": nsee.stiffness(theta),
        "k_maclaurin_Nm_per_rad": nsee.stiffness_maclaurin(theta),
    }
    return {"nseechara.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
