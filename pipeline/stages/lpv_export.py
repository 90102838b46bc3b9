"""Stage: the LPV model of eq. (lpv), exported for control design.

G(s, A) = N_tau(A) / (J_act s^2 + D_act s + N_tau(A)) with N_tau of eq. (df)
and A from the torque amplitude by eq. (nr): the paper's DF model (K = 1,
see results/derivations.md). As a state-space model per grid point,
x = (theta [rad], theta' [rad/s]), input tau_act [N m], output tau_hb [N m]:

    A = [[0, 1], [-N/J, -D/J]],  B = [[0], [1/J]],  C = [[N, 0]],  D = [[0]].

The grid of A spans A(A_tau) from the smallest to the largest torque
amplitude of the params file (pipeline.model.describing_function.scheduling_grid). ``schedule`` is the map A_tau -> A of eq. (nr) on SCHEDULE_POINTS torque
amplitudes up to the largest, so a controller can be scheduled on the
measured torque amplitude.

Writes ``lpv.json`` and ``lpv_bode.csv`` (magnitude and phase of every grid
point on a log frequency grid, for the Bode family figure).
"""

import json

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque, df_stiffness, scheduling_grid
from pipeline.model.linear_sea_relations import transfer_function
from pipeline.model.result_names import PAPER_DF

WRITES = {
    "lpv.json": "eq. (23) as state-space matrices (A, B, C, D; x = theta, theta-dot, input tau_act, output tau_hb) at each DF amplitude of a grid covering the params amplitudes, the scheduling map A(A_tau) of eq. (22), units; loads into python-control in two lines (docs/beyond.md)",
    "lpv_bode.csv": "magnitude and phase of every grid point of `lpv.json`, 0.1-100 Hz",
}
READS = ()

SCHEDULE_POINTS = 61
BODE_HZ = np.logspace(-1, 2, 301)  # 0.1 .. 100 Hz


def state_space(N, J, D):
    """(A, B, C, D) of eq. (lpv) at stiffness N [N m/rad]."""
    return [[0.0, 1.0], [-N / J, -D / J]], [[0.0], [1.0 / J]], [[N, 0.0]], [[0.0]]


def build(params):
    J, D = params.actuator.J_act, params.actuator.D_act
    nsee = params.nsee
    A, N = scheduling_grid(params.nsee, params.experiment.torque_amplitudes_Nm)
    amps = np.array(params.experiment.torque_amplitudes_Nm)
    tau = np.linspace(0.0, amps[-1], SCHEDULE_POINTS)[1:]
    law = nsee.law(PAPER_DF[1])
    points = []
    for a, n in zip(A, N):
        Am, Bm, Cm, Dm = state_space(float(n), J, D)
        points.append({"A_rad": float(a), "N_Nm_per_rad": float(n), "A": Am, "B": Bm, "C": Cm, "D": Dm})
    doc = {
        "model": "eq. (lpv): G(s, A) = N_tau(A) / (J_act s^2 + D_act s + N_tau(A)); N_tau of eq. (df), A of eq. (nr)",
        "params": params.source,
        "units": {
            "state": ["theta [rad]", "theta_dot [rad/s]"],
            "input": "tau_act [N m]",
            "output": "tau_hb [N m]",
            "A_rad": "rad",
            "N_Nm_per_rad": "N m/rad",
            "time": "s",
        },
        "J_act_kgm2": J,
        "D_act_Nm_s_per_rad": D,
        "points": points,
        "schedule": {
            "amplitude_Nm": [float(x) for x in tau],
            "A_rad": [float(x) for x in amplitude_from_torque(law, tau)],
            "params_amplitudes_Nm": [float(x) for x in amps],
            "params_A_rad": [float(x) for x in amplitude_from_torque(law, amps)],
            "params_N_Nm_per_rad": [float(x) for x in df_stiffness(nsee, amps, *PAPER_DF)],
        },
    }
    s = 2j * np.pi * BODE_HZ
    G = transfer_function(s[None, :], J, D, N[:, None])  # eq. (seatf) at N_tau(A): eq. (lpv)
    bode = {
        "A_rad": np.repeat(A, BODE_HZ.size),
        "freq_Hz": np.tile(BODE_HZ, A.size),
        "magnitude_dB": (20 * np.log10(np.abs(G))).ravel(),
        "phase_deg": np.degrees(np.unwrap(np.angle(G), axis=1)).ravel(),
    }
    return {"lpv.json": json.dumps(doc, indent=1) + "\n", "lpv_bode.csv": stage.csv_text(bode)}


if __name__ == "__main__":
    stage.main(build)
