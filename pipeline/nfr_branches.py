"""Stage: the steady-state frequency response branches, three balances.

Beyond the paper. At every torque amplitude of the params file, over the
sweep range:

- ``df_maclaurin``, ``df_exact``: the first-harmonic balance with the
  closed-form DF of the Maclaurin law (eq. df) and with the numerical DF of
  the exact law (pipeline.first_harmonic), stability from the slow flow;
- ``multiharmonic``: the AFT harmonic balance of the exact physical model
  (pipeline.multiharmonic), stability from Floquet multipliers.

Each branch is written in order along the curve, its folds inserted where
they lie. ``gain_dB`` is the first-harmonic gain N(A) A / A_tau for the DF
balances and RMS(tau_hb)/RMS(tau_act) for the multi-harmonic one (the
steady-state gain of Sec. IV); ``deflection_rad`` is A, or max |theta(t)|.
``residual`` is the balance residual over A_tau (the multi-harmonic one at
the point's own H), ``omitted`` the largest omitted harmonic over A_tau,
``critical_multiplier`` the Floquet multiplier of largest modulus (real when
it is outside the unit circle: +1 crossings away from a fold break the
half-wave symmetry, -1 crossings double the period).

Writes ``nfr_branches.csv``.
"""

from dataclasses import replace

import numpy as np

from pipeline import first_harmonic, multiharmonic, stage

METHODS = ("df_maclaurin", "df_exact", "multiharmonic")
COLUMNS = ("method", "amplitude_Nm", "freq_Hz", "gain_dB", "deflection_rad", "stable", "fold", "harmonics", "residual", "omitted", "critical_multiplier")


def first_harmonic_rows(params, law_name, amplitude_Nm):
    """Columns of one DF balance branch, in phase order, folds inserted."""
    J, D = params.actuator.J_act, params.actuator.D_act
    exp = params.experiment
    law = first_harmonic.df_law(params.nsee, law_name)
    curve, folds = first_harmonic.response_curve(law, J, D, amplitude_Nm)
    phi = np.concatenate([curve["phi"], [f.phi for f in folds]])
    A = np.concatenate([curve["A"], [f.A for f in folds]])
    omega = first_harmonic.frequency(J, D, amplitude_Nm, A, phi)
    kind = np.array([""] * curve["phi"].size + [f.kind for f in folds], dtype=object)
    order = np.argsort(phi, kind="stable")
    phi, A, omega, kind = phi[order], A[order], omega[order], kind[order]
    f = omega / (2 * np.pi)
    keep = (f >= exp.sweep_freq_min_Hz) & (f <= exp.sweep_freq_max_Hz)
    A, omega, kind = A[keep], omega[keep], kind[keep]
    n = A.size
    return dict(
        method=np.full(n, law.name),
        amplitude_Nm=np.full(n, float(amplitude_Nm)),
        freq_Hz=omega / (2 * np.pi),
        gain_dB=20 * np.log10(first_harmonic.gain(law, amplitude_Nm, A)),
        deflection_rad=A,
        stable=np.where(first_harmonic.stability_determinant(law, J, D, A, omega) > 0, "true", "false"),
        fold=kind.astype(str),
        harmonics=np.ones(n, dtype=int),
        residual=np.abs(first_harmonic.residual(law, J, D, amplitude_Nm, A, omega)),
        omitted=np.full(n, np.nan),
        critical_multiplier=np.full(n, np.nan),
    )


def multiharmonic_rows(params, amplitude_Nm):
    """Columns of the multi-harmonic branch, in arclength order, folds inserted."""
    J, D = params.actuator.J_act, params.actuator.D_act
    exp = params.experiment
    b = multiharmonic.branch(params.nsee, J, D, amplitude_Nm, 2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz)
    X, omega = list(b.coefficients), list(b.omega)
    H, kind = list(b.harmonics), [""] * len(X)
    for f in reversed(b.folds):  # insert from the end so that indices stay valid
        at = f["index"] + 1
        X.insert(at, f["coefficients"])
        omega.insert(at, f["omega"])
        H.insert(at, f["harmonics"])
        kind.insert(at, f["kind"])
    X, omega = np.array(X), np.array(omega)
    problem = b.problem
    # each point at its own truncation: the solver's residual, and what it leaves out
    own = [(replace(problem, harmonics=h), x[: 2 * h]) for h, x in zip(H, X)]
    residual = np.array([np.linalg.norm(multiharmonic.residual(p, x, w)[0]) for (p, x), w in zip(own, omega)]) / amplitude_Nm
    omitted = np.array([multiharmonic.omitted_harmonic(p, x) for p, x in own])
    mu = multiharmonic.floquet_multipliers(problem, X, omega)
    # the multiplier of largest modulus; real whenever it is outside the unit circle
    # (a complex pair has modulus sqrt(exp(-D T / J)) < 1)
    critical = mu[np.arange(mu.shape[0]), np.argmax(np.abs(mu), axis=1)].real
    f = omega / (2 * np.pi)
    keep = f <= exp.sweep_freq_max_Hz
    n = int(keep.sum())
    return dict(
        method=np.full(n, "multiharmonic"),
        amplitude_Nm=np.full(n, float(amplitude_Nm)),
        freq_Hz=f[keep],
        gain_dB=20 * np.log10(multiharmonic.gain_rms(problem, X[keep])),
        deflection_rad=multiharmonic.deflection_amplitude(problem, X[keep]),
        stable=np.where(np.abs(critical[keep]) < 1, "true", "false"),
        fold=np.array(kind)[keep],
        harmonics=np.array(H)[keep],
        residual=residual[keep],
        omitted=omitted[keep],
        critical_multiplier=critical[keep],
    )


def build(params):
    parts = []
    for a in params.experiment.torque_amplitudes_Nm:
        parts.append(first_harmonic_rows(params, "maclaurin", a))
        parts.append(first_harmonic_rows(params, "exact", a))
        parts.append(multiharmonic_rows(params, a))
    columns = {k: np.concatenate([p[k] for p in parts]) for k in COLUMNS}
    return {"nfr_branches.csv": stage.csv_text(columns)}


if __name__ == "__main__":
    stage.main(build)
