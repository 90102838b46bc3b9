"""0 dB crossings of a sampled gain, and why one may not exist.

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
    """The 0 dB crossing [Hz] under ``rule``, NaN if none (see zero_crossing)."""
    return zero_crossing(freq_hz, gain_db, rule)[0]
