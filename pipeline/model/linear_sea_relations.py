"""Linear SEA relations of paper Sec. II-A, and their use on the NSEE.

The paper writes J_sea in eqs. (wsat) and (kdes); in the model of
Fig. sea and eq. (seatf) the only inertia is J_act, so J_sea is J_act here.
"""

import numpy as np

from pipeline.model.describing_function import amplitude_from_torque


def transfer_function(s, J_act, D_act, k):
    """tau_hb(s)/tau_act(s) = k / (J s^2 + D s + k). Implements eq. (seatf).

    Parameters
    ----------
    s : array_like
        Laplace variable [rad/s], complex (s = i omega on the jw axis).
    J_act : float
        Inertia [kg m^2].
    D_act : float
        Damping [N m s/rad].
    k : array_like
        Stiffness [N m/rad]; N_tau(A) here gives eq. (lpv).

    Returns
    -------
    complex or ndarray
        G(s), dimensionless.
    """
    return k / (J_act * s**2 + D_act * s + k)


def saturation_frequency(k, J_act):
    """Saturation frequency omega_sat = sqrt(k/J) [rad/s]. Implements eq. (wsat).

    This is the undamped natural frequency of eq. (seatf).

    Parameters
    ----------
    k : float or array_like
        Spring rate [N m/rad].
    J_act : float
        Inertia [kg m^2].

    Returns
    -------
    float or ndarray
        omega_sat [rad/s].
    """
    return np.sqrt(np.asarray(k, dtype=float) / J_act)


def zero_db_frequency(k, J_act, D_act):
    """Where |tau_hb/tau_act| of eq. (3) crosses 0 dB [rad/s]; NaN where it never rises to it.

    |k / (k - J w^2 + i D w)| = 1 gives (k - J w^2)^2 + (D w)^2 = k^2, so
    w^2 = (2 k J - D^2) / J^2: sqrt(2) times the resonance peak's
    w_n sqrt(1 - 2 zeta^2). For 2 k J <= D^2 the gain falls from 0 dB at once.
    This, not eq. (4), is what a 0 dB crossing of Table II compares with.

    Parameters
    ----------
    k : float or array_like
        Spring rate [N m/rad].
    J_act, D_act : float
        Inertia [kg m^2], damping [N m s/rad].

    Returns
    -------
    float or ndarray
        The 0 dB crossing [rad/s], NaN where |G| < 1 at every frequency.
    """
    k = np.asarray(k, dtype=float)
    w2 = (2 * k * J_act - D_act**2) / J_act**2
    return np.sqrt(np.where(w2 > 0, w2, np.nan))


def design_stiffness(tau_max, theta_max):
    """Linear spring rate k_sea = tau_max / theta_max [N m/rad]. Eq. (kdes).

    Parameters
    ----------
    tau_max : float or array_like
        Largest torque [N m].
    theta_max : float or array_like
        Largest deflection [rad].

    Returns
    -------
    float or ndarray
        k_sea [N m/rad].
    """
    return tau_max / theta_max


def design_stiffness_for_bandwidth(omega_sat, J_act):
    """Linear spring rate k_sea = omega_sat^2 J [N m/rad]. Eq. (kdes).

    Parameters
    ----------
    omega_sat : float or array_like
        The saturation frequency wanted [rad/s].
    J_act : float
        Inertia [kg m^2].

    Returns
    -------
    float or ndarray
        k_sea [N m/rad].
    """
    return omega_sat**2 * J_act


def secant_saturation_frequency(law, J_act, A_tau):
    """Saturation frequency [rad/s] of the linear spring equivalent at A_tau.

    The paper sizes the NSEE (Sec. IV-A) for "more than 15 Hz at +-15 Nm"
    from eqs. (wsat), (kdes) and (tns): the linear spring that reaches the
    same torque A_tau at the same deflection, k = A_tau / theta(A_tau).

    Parameters
    ----------
    law : pipeline.model.elastic_element.TorqueLaw
    J_act : float
        Inertia [kg m^2].
    A_tau : array_like
        Torque amplitudes [N m], > 0.

    Returns
    -------
    float or ndarray
        omega_sat of the secant A_tau / theta(A_tau) [rad/s].
    """
    A_tau = np.asarray(A_tau, dtype=float)
    theta = amplitude_from_torque(law, A_tau)
    return saturation_frequency(design_stiffness(A_tau, theta), J_act)
