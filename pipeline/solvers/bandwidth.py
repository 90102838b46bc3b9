"""Folds, stable pieces and 0 dB bandwidths, read off computed steady-state branches.

A branch is a table of results/nfr_branches.csv's columns (one method, one
amplitude): its points' frequency, gain, stability and fold marks, and its
pieces' ends (nfr_pieces.csv). From them: the folds of the main resonance
(jump-down the fold of highest gain, jump-up the next fold along the
branch), the stable pieces, and the bandwidths read off them on a grid of
BANDWIDTH_STEP_HZ: "guaranteed", the highest frequency up to which every
stable steady state has a gain of at least 0 dB (so whatever the history);
"best case", the highest frequency at which some stable steady state still
has. And where a settled time-domain state lies among the stable branches.
Each value comes with a status (STATUSES), never a bare NaN.
"""

import math

import numpy as np

from pipeline.model.result_names import BRANCH_METHODS
from pipeline.solvers.crossings import is_jump

# The methods of folds.csv: the balances, the stepped sweeps (each finds one fold) and the runs from rest.
FOLD_METHODS = BRANCH_METHODS + ("sweep_up", "sweep_down", "from_rest")

BANDWIDTH_STEP_HZ = 0.01


# What a fold, jump or bandwidth cell of folds.csv / bandwidth.csv holds.
STATUSES = {
    "found": "inside the sweep range",
    "none_in_range": "none inside the sweep range: the response is single-valued there (no hysteresis), or its fold lies outside the range",
    "above_range": "above the sweep range",
    "below_range": "below the sweep range",
    "torque_peak": "the branch reaches the NSEE's torque-peak deflection first, where its static range ends",
    "not_applicable": "this method does not measure it",
    "not_found": "no branch was computed",
    "no_stable_state": "the branch has no stable state inside the sweep range",
}


def select_rows(table, **match):
    """The rows of ``table`` ({column: array}) whose columns equal ``match``'s values."""
    sel = np.ones(len(next(iter(table.values()))), dtype=bool)
    for k, v in match.items():
        sel &= table[k] == v
    return {k: c[sel] for k, c in table.items()}


def torque_peak_limits(pieces):
    """Frequencies [Hz] where a branch's pieces meet the torque-peak deflection."""
    at = [pieces["to_Hz"][pieces["to_end"] == "torque_peak"], pieces["from_Hz"][pieces["from_end"] == "torque_peak"]]
    return np.sort(np.concatenate(at))


def _excursion(pieces, f_min, f_max):
    """ "above_range" / "below_range" if the branch leaves the sweep range there and comes back, else None."""
    for k in range(pieces["piece"].size - 1):
        if pieces["to_end"][k] == "range_end" and pieces["from_end"][k + 1] == "range_end":
            top = pieces["to_Hz"][k] - f_min > f_max - pieces["to_Hz"][k]
            return "above_range" if top else "below_range"
    return None


def balance_folds(branch, pieces, f_min, f_max):
    """((jump_down_Hz, status), (jump_up_Hz, status)) of one branch's main resonance.

    Jump-down is the fold of highest gain, jump-up the next fold along the
    branch. Where the branch reaches the torque-peak deflection, the main
    resonance's folds lie past the static range; where it leaves the sweep
    range and comes back, its fold lies outside it: a multi-harmonic piece
    runs on between its ends at the range's, so a fold it passes outside
    the range is "below_range" or "above_range" too, not a value.
    """
    down, up = _balance_folds(branch, pieces, f_min, f_max)
    return _inside(down, f_min, f_max), _inside(up, f_min, f_max)


def _inside(value, f_min, f_max):
    """A (Hz, status) pair, its "found" value outside [f_min, f_max] turned into where it lies."""
    x, status = value
    if status == "found" and x < f_min:
        return math.nan, "below_range"
    if status == "found" and x > f_max:
        return math.nan, "above_range"
    return value


def _balance_folds(branch, pieces, f_min, f_max):
    """balance_folds, its folds wherever the branch's points lie."""
    if not branch["freq_Hz"].size:
        return (math.nan, "not_found"), (math.nan, "not_found")
    if torque_peak_limits(pieces).size:
        return (math.nan, "torque_peak"), (math.nan, "torque_peak")
    rows = np.flatnonzero(branch["fold"] != "")
    down = [i for i in rows if branch["fold"][i] == "jump_down"]
    outside = _excursion(pieces, f_min, f_max)
    if not down:
        # the resonance folds outside the range; a jump-up fold may still lie inside
        up = [i for i in rows if branch["fold"][i] == "jump_up"]
        down_status = outside or "none_in_range"
        if outside == "above_range" and up:
            return (math.nan, down_status), (float(branch["freq_Hz"][up[0]]), "found")
        return (math.nan, down_status), (math.nan, "none_in_range" if outside is None else down_status)
    top = max(down, key=lambda i: branch["gain_dB"][i])
    after = [i for i in rows if i > top]
    if after and branch["fold"][after[0]] == "jump_up":
        return (float(branch["freq_Hz"][top]), "found"), (float(branch["freq_Hz"][after[0]]), "found")
    return (float(branch["freq_Hz"][top]), "found"), (
        math.nan,
        "below_range" if outside == "below_range" else "none_in_range",
    )


def sweep_jump(jumps, amplitude, direction):
    """(Hz, status) of the first jump of a stepped sweep in its own direction."""
    j = select_rows(jumps, amplitude_Nm=amplitude, direction=direction)
    if not j["from_Hz"].size:
        return math.nan, "none_in_range"
    sign = -1 if direction == "up" else 1  # up-sweeps fall off, down-sweeps jump up
    hits = np.flatnonzero(sign * (j["to_dB"] - j["from_dB"]) > 0)
    return (
        (float(0.5 * (j["from_Hz"][hits[0]] + j["to_Hz"][hits[0]])), "found")
        if hits.size
        else (math.nan, "none_in_range")
    )


def from_rest_jump(phs, amplitude):
    """(Hz, status): middle of the largest steady-state jump down of the from-rest sweep."""
    fine = phs["grid_step_Hz"] == phs["grid_step_Hz"].min()
    c = select_rows({k: v[fine] for k, v in phs.items()}, amplitude_Nm=amplitude)
    order = np.argsort(c["freq_Hz"])
    f, g = c["freq_Hz"][order], c["gain_steady_dB"][order]
    drops = [i for i in range(f.size - 1) if g[i + 1] < g[i] and is_jump(g[i], g[i + 1])]
    if not drops:
        return math.nan, "none_in_range"
    i = max(drops, key=lambda i: g[i] - g[i + 1])
    return float(0.5 * (f[i] + f[i + 1])), "found"


def stable_pieces(branch):
    """Runs of consecutive stable points, split at folds and between pieces: each monotone in f."""
    runs = []
    n = branch["freq_Hz"].size
    cuts = np.flatnonzero(np.diff(branch["piece"]) != 0) + 1
    for lo, hi in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [n]])):
        start = None
        for i in range(lo, hi + 1):
            ok = i < hi and branch["stable"][i] == "true"
            cut = i < hi and branch["fold"][i] != ""
            if ok and start is None:
                start = i
            if start is not None and (not ok or cut or i == hi):
                end = i + 1 if (ok and cut) else i
                if end - start >= 2:
                    runs.append((start, end))
                start = i if (ok and cut) else None
    return runs


def branch_bandwidths(branch, pieces, f_min, f_max):
    """((guaranteed_Hz, status), (best_case_Hz, status)) of one branch of results/nfr_branches.csv.

    Read on a BANDWIDTH_STEP_HZ grid over the stable pieces. Status
    "above_range" / "below_range" where the bandwidth lies outside the sweep
    range (value NaN); "torque_peak" where the branch reaches the
    torque-peak deflection at or below the value (the value is that of the
    states inside the static range).
    """
    if not branch["freq_Hz"].size:
        return (math.nan, "not_found"), (math.nan, "not_found")
    grid = np.round(np.arange(f_min, f_max + 0.5 * BANDWIDTH_STEP_HZ, BANDWIDTH_STEP_HZ), 9)
    lowest = np.full(grid.size, np.inf)
    highest = np.full(grid.size, -np.inf)
    runs = stable_pieces(branch)
    if not runs:
        return (math.nan, "no_stable_state"), (math.nan, "no_stable_state")
    for a, b in runs:
        f, g = branch["freq_Hz"][a:b], branch["gain_dB"][a:b]
        order = np.argsort(f)
        f, g = f[order], g[order]
        inside = (grid >= f[0]) & (grid <= f[-1])
        gi = np.interp(grid[inside], f, g)
        lowest[inside] = np.minimum(lowest[inside], gi)
        highest[inside] = np.maximum(highest[inside], gi)
    below = np.flatnonzero(lowest < 0)
    if not below.size:
        guaranteed = (math.nan, "above_range")
    elif below[0] == 0:
        guaranteed = (math.nan, "below_range")
    else:
        guaranteed = (float(grid[below[0] - 1]), "found")
    above = np.flatnonzero(highest >= 0)
    if not above.size:
        best = (math.nan, "below_range")
    elif above[-1] == grid.size - 1:
        best = (math.nan, "above_range")
    else:
        best = (float(grid[above[-1]]), "found")
    limits = torque_peak_limits(pieces)

    def qualified(value):
        x, status = value
        reached = limits.size and (
            status == "above_range" or (status == "found" and limits[0] <= x + BANDWIDTH_STEP_HZ)
        )
        return (x, "torque_peak") if reached else value

    return qualified(guaranteed), qualified(best)


def sorted_stable_pieces(branch, changes_hz=()):
    """(freq_Hz, gain_dB) of each of ``stable_pieces``, in increasing frequency: what ``stable_gain_at`` reads.

    ``changes_hz``: where the branch's stability changes between two of its
    points (its located symmetry-breaking and period-doubling points,
    bifurcations.csv). A piece whose end point neighbours an unstable point
    across such a frequency reaches it, the gain interpolated between the
    two: the stable orbits begin at the bifurcation, not at the first
    stable point the continuation happened to step on.
    """
    changes = np.sort(np.asarray(changes_hz, dtype=float))
    f_all, g_all, piece = branch["freq_Hz"], branch["gain_dB"], branch["piece"]
    out = []
    for a, b in stable_pieces(branch):
        fr, g = list(f_all[a:b]), list(g_all[a:b])
        for end, beyond in ((a, a - 1), (b - 1, b)):
            if not (0 <= beyond < f_all.size and piece[beyond] == piece[end] and branch["stable"][beyond] != "true"):
                continue
            f0, f1 = f_all[end], f_all[beyond]
            inside = changes[(changes > min(f0, f1)) & (changes < max(f0, f1))]
            if inside.size == 1:
                w = (inside[0] - f0) / (f1 - f0)
                fr.append(float(inside[0]))
                g.append(float(g_all[end] + w * (g_all[beyond] - g_all[end])))
        fr, g = np.array(fr), np.array(g)
        order = np.argsort(fr)
        out.append((fr[order], g[order]))
    return out


def stable_gain_at(pieces, f, tol_hz=0.0):
    """Gains [dB] of every stable piece (``sorted_stable_pieces``) of a branch at frequency f (interpolated).

    A piece that ends within ``tol_hz`` of f gives its end's gain: a step
    located to tol_hz of a fold may lie just past the branch's own fold.
    """
    out = []
    for fr, g in pieces:
        at = min(max(f, fr[0]), fr[-1])
        if abs(at - f) <= tol_hz:
            out.append(float(np.interp(at, fr, g)))
    return out


def asymmetric_branch(asym, amplitude_Nm):
    """The asymmetric families of one amplitude as a branch table for ``sorted_stable_pieces``: a piece per family, its folds as folds."""
    c = select_rows(asym, amplitude_Nm=amplitude_Nm)
    return dict(c, piece=c["family"], fold=np.where(c["point"] == "symmetry_breaking", "", c["point"]))


def settled_on_branches(branches, asym, bifurcations, a, freq_hz, gain_db, tol_hz):
    """Per settled period-1 state at amplitude a: which stable branch it lies on and its gap [dB] to it.

    A state between a branch's last unstable and first stable point counts
    from the located bifurcation between them on (``sorted_stable_pieces``).

    Returns
    -------
    (list of str, list of float)
        "symmetric" (within SETTLED_GAP_DB of a stable multi-harmonic
        branch), "asymmetric" (of a stable asymmetric family) or "none",
        and the gap to the nearest stable state of that kind (NaN for "none").
    """
    changes = {
        family: bifurcations["freq_Hz"][
            (bifurcations["amplitude_Nm"] == a)
            & (bifurcations["family"] == family)
            & np.isin(bifurcations["kind"], ("symmetry_breaking", "period_doubling"))
            & (bifurcations["status"] != "not_located")
        ]
        for family in ("symmetric", "asymmetric")
    }
    tables = [
        (kind, sorted_stable_pieces(table, changes[kind]) if table["freq_Hz"].size else [])
        for kind, table in (
            ("symmetric", select_rows(branches, method="multiharmonic", amplitude_Nm=a)),
            ("asymmetric", asymmetric_branch(asym, a)),
        )
    ]
    kinds, gaps = [], []
    for f, g in zip(freq_hz, gain_db):
        for kind, pieces in tables:
            near = stable_gain_at(pieces, f, tol_hz)
            gap = min((abs(g - x) for x in near), default=math.inf)
            if gap <= SETTLED_GAP_DB:
                kinds.append(kind)
                gaps.append(gap)
                break
        else:
            kinds.append("none")
            gaps.append(math.nan)
    return kinds, gaps


SETTLED_GAP_DB = 0.2  # a settled time-domain state this close in gain to a stable branch lies on it


def under_guaranteed(points, guaranteed_hz):
    """Points below 0 dB at or under the guaranteed bandwidth: where a stable one would lower it."""
    return (points["gain_dB"] < 0) & (points["freq_Hz"] <= guaranteed_hz)


def every_family(row, asym, subharmonics, capped=()):
    """(frequency [Hz], status) of the guaranteed bandwidth over every orbit family found, at one amplitude.

    The harmonic balance's guaranteed bandwidth ("holds"; "holds_continued"
    where the amplitude is one of ``capped``, whose families the build's cap
    left partly uncontinued), or the lowest frequency under it of a stable
    asymmetric or subharmonic state below 0 dB ("lowered": up to there every
    stable state found transmits at least 0 dB); the guaranteed bandwidth's
    own status where it has none.
    """
    (g, status), _ = row["bw"]["multiharmonic"]
    if status != "found":
        return g, status
    low = [
        table["freq_Hz"][(table["amplitude_Nm"] == row["a"]) & (table["stable"] == "true") & under_guaranteed(table, g)]
        for table in (asym, subharmonics)
    ]
    low = np.concatenate(low)
    if low.size:
        return float(low.min()), "lowered"
    return g, "holds_continued" if row["a"] in capped else "holds"


def capped_amplitudes(*ranges):
    """The amplitudes [N m] at which a ranges table has a ``capped`` row."""
    return {float(a) for r in ranges for a in r["amplitude_Nm"][r["status"] == "capped"]}


def found_all_folds(branch):
    return [float(f) for f in branch["freq_Hz"][branch["fold"] != ""]]


def unfolded_instability(branch):
    """(lowest, highest [Hz], extreme multiplier) of unstable runs not ending at a fold."""
    runs, start = [], None
    n = branch["freq_Hz"].size
    for i in range(n + 1):
        bad = i < n and branch["stable"][i] == "false" and branch["fold"][i] == ""
        if bad and start is None:
            start = i
        if not bad and start is not None:
            ends_at_fold = (start > 0 and branch["fold"][start - 1] != "") or (i < n and branch["fold"][i] != "")
            if not ends_at_fold:
                f, mu = branch["freq_Hz"][start:i], branch["critical_multiplier"][start:i]
                runs.append((float(f.min()), float(f.max()), float(mu[np.argmax(np.abs(mu))])))
            start = None
    return runs
