"""0 dB crossings of a sampled gain, and why one may not exist; jumps between sweep steps.

Table II of the paper gives the frequency at which the gain crosses 0 dB
but not the rule it was read with. Three rules, all defined for a gain that
is not monotone in frequency (a hardening spring's response jumps down past
resonance):

- ``first_below_after_peak``: the first grid frequency above the gain's
  maximum whose gain is below 0 dB;
- ``last_at_or_above``: the highest grid frequency whose gain is >= 0 dB,
  when a lower gain follows it on the grid;
- ``interpolated``: the 0 dB point by linear interpolation in dB between
  that last frequency and the next grid frequency.

Where a rule has no answer on the grid, the value is NaN and the status
(CROSSING_STATUSES) says why, so that a report can say what to change.
"""

import math

import numpy as np

RULES = ("first_below_after_peak", "last_at_or_above", "interpolated")
CROSSING_STATUSES = {
    "found": "the gain crosses 0 dB inside the sweep range",
    "above_range": "the gain is still at or above 0 dB at the top of the sweep range: raise sweep_freq_max_Hz",
    "below_throughout": "the gain is below 0 dB at every swept frequency: it falls from 0 dB (its static value) below sweep_freq_min_Hz, or never rises to it",
}


def zero_crossing(freq_hz, gain_db, rule):
    """(frequency [Hz], status) of the 0 dB crossing under ``rule``.

    Parameters
    ----------
    freq_hz : array_like
        Increasing grid frequencies [Hz].
    gain_db : array_like
        Gain at each [dB].
    rule : str
        One of RULES.

    Returns
    -------
    (float, str)
        The crossing, NaN when the rule has no answer on the grid; a key
        of CROSSING_STATUSES.
    """
    if rule not in RULES:
        raise ValueError(f"unknown crossing rule {rule!r}; expected one of {RULES}")
    f, g = np.asarray(freq_hz, dtype=float), np.asarray(gain_db, dtype=float)
    above = np.flatnonzero(g >= 0)
    if not above.size:
        return math.nan, "below_throughout"
    if rule == "first_below_after_peak":
        below = np.flatnonzero((np.arange(g.size) > np.argmax(g)) & (g < 0))
        return (float(f[below[0]]), "found") if below.size else (math.nan, "above_range")
    j = above[-1]
    if j == g.size - 1:
        return math.nan, "above_range"
    if rule == "last_at_or_above":
        return float(f[j]), "found"
    return float(f[j] + (f[j + 1] - f[j]) * g[j] / (g[j] - g[j + 1])), "found"


def zero_crossing_frequency(freq_hz, gain_db, rule):
    """The 0 dB crossing [Hz] under ``rule``, NaN if none (see zero_crossing).

    Parameters
    ----------
    freq_hz, gain_db : array_like
        One sweep: frequencies [Hz], increasing, and gains [dB].
    rule : str
        One of RULES.

    Returns
    -------
    float
        The crossing [Hz], or NaN.
    """
    return zero_crossing(freq_hz, gain_db, rule)[0]


# The paper's claim on Table II: the two models' crossings agree within this [Hz].
CLAIMED_AGREEMENT_HZ = 1.0


def stated_method(grid_step_hz):
    """The paper's stated Table II method, in words, on a grid of grid_step_hz.

    Parameters
    ----------
    grid_step_hz : float
        The sweep grid's step [Hz].

    Returns
    -------
    str
        A sentence for the reports.
    """
    return f"eq. (gain) over [T, 2T] from rest, {grid_step_hz:g} Hz grid, the first frequency below 0 dB after the peak, the DF of eq. (df) at A from eq. (nr)"


def agreement_verdict(physical_hz, df_hz, amplitudes_nm, how):
    """(verdict, sentence): do the two models' crossings agree within CLAIMED_AGREEMENT_HZ?

    Judged like for like: both rows under one definition (``how``, in
    words), over the amplitudes where both crossings lie in the range.

    Parameters
    ----------
    physical_hz, df_hz : array_like
        Each model's crossing [Hz] per amplitude (NaN: none found).
    amplitudes_nm : array_like
        The torque amplitudes [N m].
    how : str
        How the crossings were read, for the sentence.

    Returns
    -------
    (str, str)
        The verdict ("reproduced", "partly", "not reproduced") and its sentence.
    """
    gap = np.abs(np.asarray(physical_hz, dtype=float) - np.asarray(df_hz, dtype=float))
    ok = np.isfinite(gap)
    tol = CLAIMED_AGREEMENT_HZ
    if not ok.any():
        return (
            "not testable",
            f"Under the paper's stated method for both models ({how}) no amplitude has both crossings inside the sweep range, so the claim that they agree within +-{tol:g} Hz cannot be tested here.",
        )
    within = int(np.sum(gap[ok] <= tol))
    worst = int(np.argmax(np.where(ok, gap, -np.inf)))
    verdict = "reproduced" if within == ok.sum() else ("partly" if within else "not reproduced")
    return verdict, (
        f"Under the paper's stated method, the same for both models ({how}), the DF model's 0 dB crossings differ from the physical model's by "
        f"{gap[ok].min():.1f}-{gap[ok].max():.1f} Hz (largest at +-{amplitudes_nm[worst]:g} N m), within +-{tol:g} Hz at {within} of {int(ok.sum())} amplitudes"
        + (f" (at {int((~ok).sum())} more, a crossing lies outside the sweep range)" if (~ok).any() else "")
        + f": the paper's claim that they agree within +-{tol:g} Hz is {verdict}."
    )


# A jump: in one step the gain changes by a factor of more than JUMP_RATIO
# and RMS(tau_hb) by more than JUMP_GAIN RMS(tau_act). The second keeps out
# the -60 dB responses that a slow drift moves by several dB. A coarse step
# that jumps is located; a located jump happens within one fine step, which
# no continuous branch climbs by a factor 2.
JUMP_RATIO = 2.0
JUMP_GAIN = 0.5


def is_jump(gain_dB, next_gain_dB):
    """Whether a step from gain_dB to next_gain_dB [dB] is a jump.

    Parameters
    ----------
    gain_dB, next_gain_dB : float or array_like
        The gains [dB] before and after the step.

    Returns
    -------
    bool or ndarray of bool
    """
    g0, g1 = 10 ** (gain_dB / 20), 10 ** (next_gain_dB / 20)
    return max(g0, g1) > JUMP_RATIO * min(g0, g1) and abs(g1 - g0) > JUMP_GAIN
