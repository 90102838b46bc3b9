"""Stage: the backbone curves of the NSEE (beyond the paper).

The frequency of the undamped free orbit against its amplitude, over the
static range (BACKBONE_POINTS amplitudes, geometrically from
BACKBONE_FROM of the torque-peak deflection up to it, and the static
deflection of each torque amplitude of the params file), three ways
(pipeline.solvers.free_response): exact, by quadrature of the energy integral;
by harmonic balance of the exact law; and by the describing function,
sqrt(N(A) / J), for the exact law's DF and for the paper's (eq. df). The
paper's DF model takes the deflection A at the torque amplitude whose
static deflection it is (eq. nr, the paper's inversion law):
``static_torque_Nm``, so its natural frequency at that A_tau is
``freq_paper_df_Hz``.

Writes ``backbones.csv``.
"""

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque, describing_function, df_stiffness
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers import free_response

WRITES = {
    "backbones.csv": "beyond the paper: the undamped free response's frequency against its amplitude `deflection_rad` over the static range (`point`: `grid`, or `params` at the static deflection of a torque amplitude of the params file): exact (`freq_exact_Hz`, quadrature of the energy integral, `exact_status`: `ok` or `not_converged`), by harmonic balance of the exact law (`freq_hb_Hz`, with `harmonics`, `hb_residual` and `hb_omitted` relative to the orbit's first-harmonic torque, and `status`: `ok`, `truncated`, `not_converged`), and by the describing function sqrt(N(A)/J) of the exact law (`freq_df_exact_Hz`) and of eq. (20) (`freq_paper_df_Hz`, the paper's natural frequency at the torque amplitude `static_torque_Nm` whose static deflection is A under eq. (22))",
}
READS = ()

BACKBONE_POINTS = 80
BACKBONE_FROM = 1e-3  # of the torque-peak deflection


def amplitudes(nsee, torque_amplitudes_Nm):
    """The backbone's orbit amplitudes [rad], and which are the params file's.

    Geometric up to the torque-peak deflection, plus the static deflection
    (eq. nr, the paper's inversion law) of each torque amplitude of the
    params file.

    Returns
    -------
    (ndarray, ndarray of str)
        A [rad], increasing, and "grid" or "params" for each.
    """
    grid = np.geomspace(BACKBONE_FROM, 1.0, BACKBONE_POINTS) * nsee.peak_deflection
    own = amplitude_from_torque(nsee.law(PAPER_DF[1]), np.asarray(torque_amplitudes_Nm, dtype=float))
    A = np.concatenate([grid, own])
    order = np.argsort(A, kind="stable")
    return A[order], np.array(["grid"] * grid.size + ["params"] * own.size)[order]


def build(params):
    nsee, J = params.nsee, params.actuator.J_act
    A, point = amplitudes(nsee, params.experiment.torque_amplitudes_Nm)
    hb = free_response.harmonic_balance_backbone(nsee, J, A)
    hz = 1 / (2 * np.pi)
    static_torque = nsee.law(PAPER_DF[1]).torque(A)
    exact = free_response.exact_frequency(nsee, J, A)
    columns = {
        "point": point,
        "deflection_rad": A,
        "freq_exact_Hz": exact * hz,
        "exact_status": np.where(np.isfinite(exact), "ok", "not_converged"),
        "freq_hb_Hz": hb["omega"] * hz,
        "freq_df_exact_Hz": np.sqrt(describing_function(nsee, A, "exact") / J) * hz,
        "freq_paper_df_Hz": np.sqrt(df_stiffness(nsee, static_torque, *PAPER_DF) / J) * hz,
        "static_torque_Nm": static_torque,
        "harmonics": hb["harmonics"],
        "hb_residual": hb["residual"],
        "hb_omitted": hb["omitted"],
        "status": hb["status"],
    }
    return {"backbones.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
