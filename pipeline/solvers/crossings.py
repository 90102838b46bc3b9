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

from pipeline.model.result_names import PAPER_DF

RULES = ("first_below_after_peak", "last_at_or_above", "interpolated")
# The rule this reproduction reads Table II with, the paper giving none.
STATED_RULE = RULES[0]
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
    return (
        f"the paper's eq. (gain) over [T, 2T] from rest and the DF of eq. (df) at A from eq. (nr); the paper gives neither grid nor crossing rule, "
        f"so the reproduction chose its {grid_step_hz:g} Hz grid and the first frequency below 0 dB after the peak"
    )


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
            f"Under one definition for both models ({how}) no amplitude has both crossings inside the sweep range, so the claim that they agree within +-{tol:g} Hz cannot be tested here.",
        )
    within = int(np.sum(gap[ok] <= tol))
    largest = np.flatnonzero(ok & np.isclose(gap, gap[ok].max(), rtol=0, atol=1e-9))
    at = ", ".join(f"+-{amplitudes_nm[i]:g}" for i in largest)
    verdict = "reproduced" if within == ok.sum() else ("partly" if within else "not reproduced")
    return verdict, (
        f"Under one definition for both models ({how}), the DF model's 0 dB crossings differ from the physical model's by "
        f"{gap[ok].min():.1f}-{gap[ok].max():.1f} Hz (largest, {gap[ok].max():.1f} Hz, at {at} N m), within +-{tol:g} Hz at {within} of {int(ok.sum())} amplitudes"
        + (f" (at {int((~ok).sum())} more, a crossing lies outside the sweep range)" if (~ok).any() else "")
        + f": the paper's claim that they agree within +-{tol:g} Hz is {verdict}."
    )


def deviations(freqs, paper):
    """(max |difference|, RMS difference) [Hz] from the paper; NaN counts as inf.

    Parameters
    ----------
    freqs, paper : array_like
        Crossings per amplitude [Hz]: reproduced, and the paper's.

    Returns
    -------
    (float, float)
        The largest and the RMS difference [Hz]; inf where a crossing is NaN.
    """
    d = np.asarray(freqs) - np.asarray(paper)
    if np.any(np.isnan(d)):
        return math.inf, math.inf
    return float(np.max(np.abs(d))), float(np.sqrt(np.mean(d**2)))


PRINTED_HZ = 0.5  # the paper prints its crossings to 1 Hz: a value within this of one is that value


def mixed_definitions(inter, amplitudes):
    """The paper's two rows read with two different definitions, in one sentence ('' without the paper's amplitudes).

    The physical model's steady-state gain against the DF model's (the
    paper's DF) eq. (gain) window [T, 2T], on the coarsest grid with
    STATED_RULE (``inter``: the columns of table2_interpretations.csv):
    how far each is from its row of the paper, and whether the two agree
    as the paper says they do.

    Parameters
    ----------
    inter : dict of array
        table2_interpretations.csv's columns (model, stiffness, inversion,
        gain_definition, grid_step_Hz, crossing_rule, amplitude_Nm,
        paper_Hz, reproduced_Hz).
    amplitudes : array_like
        The torque amplitudes [N m].

    Returns
    -------
    str
        The sentence, or '' where the paper's rows do not apply.
    """
    grid = max(float(g) for g in inter["grid_step_Hz"])
    rule = STATED_RULE

    def row(model, gain, **match):
        sel = (
            (inter["model"] == model)
            & (inter["gain_definition"] == gain)
            & (inter["grid_step_Hz"].astype(float) == grid)
            & (inter["crossing_rule"] == rule)
        )
        for k, v in match.items():
            sel &= inter[k] == v
        order = np.argsort(inter["amplitude_Nm"][sel].astype(float))
        return inter["reproduced_Hz"][sel][order].astype(float), inter["paper_Hz"][sel][order].astype(float)

    phys, phys_paper = row("physical", "steady_state")
    df, df_paper = row("describing_function", "eq_gain_window", stiffness=PAPER_DF[0], inversion=PAPER_DF[1])
    if phys.size != len(amplitudes) or df.size != len(amplitudes) or not np.isfinite(phys_paper).all():
        return ""
    digits = 0 if float(grid).is_integer() else 1  # STATED_RULE reads grid frequencies
    d_p, _ = deviations(phys, phys_paper)
    d_d, _ = deviations(df, df_paper)
    worst = max(d_p, d_d)
    verdict, _ = agreement_verdict(phys, df, np.asarray(amplitudes), "two definitions")
    gap = np.abs(phys - df)
    both = int(np.isfinite(gap).sum())
    if worst <= PRINTED_HZ:
        rows = "reproduce both of the paper's rows"
    elif worst <= grid:
        rows = f"come within one grid step of both of the paper's rows (at most {_number(d_p, digits)} Hz off the physical row, {_number(d_d, digits)} Hz off the DF row)"
    else:
        rows = f"are {_number(d_p, 1)} and {_number(d_d, 1)} Hz from the paper's two rows at worst"
    agree = verdict == "reproduced"
    return (
        f"Read with two different definitions, the physical model in the steady state ({_numbers(phys, digits)} Hz) and the DF model through "
        f"the [T, 2T] window ({_numbers(df, digits)} Hz), both on the {grid:g} Hz grid with the first frequency below 0 dB after the peak, "
        f"{rows} and agree with each other within +-{CLAIMED_AGREEMENT_HZ:g} Hz at {int(np.sum(gap <= CLAIMED_AGREEMENT_HZ))} of {both} amplitudes"
        + (
            ", as the paper reports: the agreement the paper reports may come from comparing two different definitions."
            if agree and worst <= grid
            else ": this pairing does not explain the paper's agreement."
        )
    )


def _number(x, digits):
    return f"{x:.{digits}f}" if np.isfinite(x) else "n/a"


def _numbers(values, digits):
    return ", ".join(_number(x, digits) for x in values)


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
