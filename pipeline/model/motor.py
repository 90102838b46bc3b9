"""The drive behind the spring: its torque, speed and heat limits (the optional [motor] table).

Beyond the paper, which treats the input torque tau_act as free. The limits
are the drive's at the actuator side of the transmission, where tau_act
acts and theta' is the motor side's speed (the output is locked, so the
deflection's rate is the drive's speed):

- |tau_act| <= peak_torque: the current limit;
- RMS(tau_act) <= continuous_torque: the thermal limit over a period;
- the speed limit, one of two forms. A DC drive's voltage limit, the line
  through the stall torque and the no-load speed: the winding needs
  V / V_max = tau_act / stall_torque + theta' / no_load_speed, so
  |tau_act / stall_torque + theta' / no_load_speed| <= 1 at every instant
  (signed: a drive braking against its motion has voltage to spare). Or a
  plain maximum speed |theta'| <= max_speed, with no torque-speed trade.

``usage`` is the largest share of each limit an orbit uses: 1 is the limit.
"""

from dataclasses import dataclass

import numpy as np

RPM = 2 * np.pi / 60  # rad/s per rpm
LIMITS = ("peak_torque", "rms_torque", "speed")  # usage's columns, in this order
NEEDS = ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W")  # needs' keys


@dataclass(frozen=True)
class Motor:
    """A drive's limits at the actuator side of the transmission, SI.

    Attributes
    ----------
    peak_torque : float
        Largest |tau_act| [N m].
    continuous_torque : float
        Largest RMS tau_act over a period [N m].
    stall_torque, no_load_speed : float or None
        The torque-speed line's ends [N m], [rad/s]; None with ``max_speed``.
    max_speed : float or None
        Largest |theta'| [rad/s]; None with the torque-speed line.
    """

    peak_torque: float
    continuous_torque: float
    stall_torque: float | None = None
    no_load_speed: float | None = None
    max_speed: float | None = None

    @property
    def speed_rule(self):
        """ "torque-speed line" or "maximum speed": which speed limit the drive has."""
        return "maximum speed" if self.max_speed is not None else "torque-speed line"

    def usage(self, tau_act, speed):
        """Share of each limit used by periodic samples of tau_act [N m] and theta' [rad/s].

        Parameters
        ----------
        tau_act, speed : ndarray, shape (..., samples)
            One period, uniformly sampled, per row.

        Returns
        -------
        ndarray, shape (..., 3)
            peak |tau_act| / peak_torque, RMS tau_act / continuous_torque and
            the speed limit's share (LIMITS order); each limit holds where <= 1.
        """
        peak = periodic_peak(tau_act) / self.peak_torque
        rms = np.sqrt(np.mean(tau_act**2, axis=-1)) / self.continuous_torque
        if self.max_speed is not None:
            speed_share = periodic_peak(speed) / self.max_speed
        else:
            speed_share = periodic_peak(tau_act / self.stall_torque + speed / self.no_load_speed)
        return np.stack([peak, rms, speed_share], axis=-1)


def needs(tau_act, speed):
    """What an unlimited drive must deliver for periodic samples of tau_act [N m] and theta' [rad/s].

    Returns
    -------
    dict of ndarray
        NEEDS: peak and RMS tau_act, peak speed and peak mechanical power
        |tau_act theta'|, each over the last axis.
    """
    values = (
        periodic_peak(tau_act),
        np.sqrt(np.mean(tau_act**2, axis=-1)),
        periodic_peak(speed),
        periodic_peak(tau_act * speed),
    )
    return dict(zip(NEEDS, values))


def periodic_peak(samples):
    """Largest |value| of each row of uniform samples over one period, between the samples.

    The parabola through the largest |sample| and its two neighbours
    (cyclically): exact to O(h^4) for a smooth peak, where the largest
    sample alone is off by O(h^2).

    Parameters
    ----------
    samples : ndarray, shape (..., n)

    Returns
    -------
    ndarray, shape (...)
    """
    y = np.abs(samples)
    i = np.argmax(y, axis=-1)[..., None]
    n = y.shape[-1]
    y0, y1, y2 = (np.take_along_axis(y, (i + d) % n, axis=-1)[..., 0] for d in (-1, 0, 1))
    curvature = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(curvature < 0, 0.5 * (y0 - y2) / curvature, 0.0)
    return y1 - 0.25 * (y0 - y2) * shift
