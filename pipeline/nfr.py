"""Stage: folds, jumps and the steady-state bandwidth (beyond the paper).

Reads the balances (nfr_branches.csv), the stepped sweeps
(stepped_sweeps.csv, stepped_jumps.csv), the from-rest sweeps of the
simulation stage (fa_phs.csv, fa_dfs.csv) and Table II (table2.csv), and
writes

- ``folds.csv``: per amplitude and method, the jump-down and jump-up
  frequencies. For a balance, the saddle-node folds of its main resonance:
  jump-down the fold of highest gain, jump-up the next fold along the branch.
  For a stepped sweep, the middle of the fine step in which it jumped
  (the first jump in its direction). For the from-rest response, the middle
  of the finest grid step across which its steady state jumps down.
- ``bandwidth.csv``: per amplitude and balance, the guaranteed and the
  best-case 0 dB bandwidth (below).
- ``nfr.md``: which frequency to call the bandwidth at each amplitude, and
  how far the paper's static-A DF is from the steady state.

Bandwidths are read off the stable branches on a grid of BANDWIDTH_STEP_HZ:
"guaranteed", the highest frequency up to which every stable steady state
has a gain of at least 0 dB (so whatever the history); "best case", the
highest frequency at which some stable steady state still has.
"""

import math

import numpy as np

from pipeline import stage
from pipeline.describing import PAPER_DF, describing_function
from pipeline.nfr_branches import METHODS
from pipeline.stepped_sweep import is_jump
from pipeline.table2 import zero_crossing_frequency

BANDWIDTH_STEP_HZ = 0.01
FOLD_METHODS = METHODS + ("sweep_up", "sweep_down", "from_rest")


def _table(path):
    cols = stage.read_csv(path)
    out = {}
    for k, v in cols.items():
        try:
            out[k] = np.array(v, dtype=float)
        except ValueError:
            out[k] = np.array(v)
    return out


def _select(table, **match):
    sel = np.ones(len(next(iter(table.values()))), dtype=bool)
    for k, v in match.items():
        sel &= table[k] == v
    return {k: c[sel] for k, c in table.items()}


def balance_folds(branch):
    """(jump_down_Hz, jump_up_Hz) of one branch's main resonance."""
    rows = np.flatnonzero(branch["fold"] != "")
    down = [i for i in rows if branch["fold"][i] == "jump_down"]
    if not down:
        return math.nan, math.nan
    top = max(down, key=lambda i: branch["gain_dB"][i])
    after = [i for i in rows if i > top]
    up = branch["freq_Hz"][after[0]] if after and branch["fold"][after[0]] == "jump_up" else math.nan
    return float(branch["freq_Hz"][top]), float(up)


def sweep_jump(jumps, amplitude, direction):
    """The first jump of a stepped sweep in its own direction [Hz], or NaN."""
    j = _select(jumps, amplitude_Nm=amplitude, direction=direction)
    sign = -1 if direction == "up" else 1  # up-sweeps fall off, down-sweeps jump up
    hits = np.flatnonzero(sign * (j["to_dB"] - j["from_dB"]) > 0)
    return float(0.5 * (j["from_Hz"][hits[0]] + j["to_Hz"][hits[0]])) if hits.size else math.nan


def from_rest_jump(phs, amplitude):
    """Middle of the largest steady-state jump down of the from-rest sweep [Hz]."""
    fine = phs["grid_step_Hz"] == phs["grid_step_Hz"].min()
    c = _select({k: v[fine] for k, v in phs.items()}, amplitude_Nm=amplitude)
    order = np.argsort(c["freq_Hz"])
    f, g = c["freq_Hz"][order], c["gain_steady_dB"][order]
    drops = [i for i in range(f.size - 1) if g[i + 1] < g[i] and is_jump(g[i], g[i + 1])]
    if not drops:
        return math.nan
    i = max(drops, key=lambda i: g[i] - g[i + 1])
    return float(0.5 * (f[i] + f[i + 1]))


def stable_pieces(branch):
    """Runs of consecutive stable points, split at folds: each monotone in f."""
    pieces, start = [], None
    n = branch["freq_Hz"].size
    for i in range(n + 1):
        ok = i < n and branch["stable"][i] == "true"
        cut = i < n and branch["fold"][i] != ""
        if ok and start is None:
            start = i
        if start is not None and (not ok or cut or i == n):
            end = i + 1 if (ok and cut) else i
            if end - start >= 2:
                pieces.append((start, end))
            start = i if (ok and cut) else None
    return pieces


def bandwidths(branch, f_min, f_max):
    """(guaranteed, best case) 0 dB bandwidth [Hz] of one branch, NaN if none."""
    grid = np.round(np.arange(f_min, f_max + 0.5 * BANDWIDTH_STEP_HZ, BANDWIDTH_STEP_HZ), 9)
    lowest = np.full(grid.size, np.inf)
    highest = np.full(grid.size, -np.inf)
    for a, b in stable_pieces(branch):
        f, g = branch["freq_Hz"][a:b], branch["gain_dB"][a:b]
        order = np.argsort(f)
        f, g = f[order], g[order]
        inside = (grid >= f[0]) & (grid <= f[-1])
        gi = np.interp(grid[inside], f, g)
        lowest[inside] = np.minimum(lowest[inside], gi)
        highest[inside] = np.maximum(highest[inside], gi)
    below = np.flatnonzero(lowest < 0)
    guaranteed = float(grid[below[0] - 1]) if below.size and below[0] > 0 else math.nan
    above = np.flatnonzero(highest >= 0)
    best = float(grid[above[-1]]) if above.size else math.nan
    return guaranteed, best


def _fmt(x, digits=2):
    return "-" if not np.isfinite(x) else f"{x:.{digits}f}"


def build(params, results):
    exp = params.experiment
    amps = exp.torque_amplitudes_Nm
    branches = _table(results / "nfr_branches.csv")
    points = _table(results / "stepped_sweeps.csv")
    jumps = _table(results / "stepped_jumps.csv")
    phs = _table(results / "fa_phs.csv")
    dfs = _table(results / "fa_dfs.csv")
    table2 = _table(results / "table2.csv")

    folds = {"amplitude_Nm": [], "method": [], "jump_down_Hz": [], "jump_up_Hz": []}
    found = {}
    for a in amps:
        for m in METHODS:
            found[a, m] = balance_folds(_select(branches, method=m, amplitude_Nm=a))
        found[a, "sweep_up"] = (sweep_jump(jumps, a, "up"), math.nan)
        found[a, "sweep_down"] = (math.nan, sweep_jump(jumps, a, "down"))
        found[a, "from_rest"] = (from_rest_jump(phs, a), math.nan)
        for m in FOLD_METHODS:
            for k, v in zip(folds, (a, m) + found[a, m]):
                folds[k].append(v)
    folds_csv = stage.csv_text({k: np.array(v) for k, v in folds.items()})

    # the paper's static-A DF model (eq. df at A from eq. nr): its steady state is eq. (lpv)
    fine = dfs["grid_step_Hz"] == dfs["grid_step_Hz"].min()
    paper_df = {k: v[fine & (dfs["stiffness"] == PAPER_DF[0]) & (dfs["inversion"] == PAPER_DF[1])] for k, v in dfs.items()}
    rows = []
    for a in amps:
        c = _select(paper_df, amplitude_Nm=a)
        order = np.argsort(c["freq_Hz"])
        static = zero_crossing_frequency(c["freq_Hz"][order], c["gain_steady_dB"][order], "interpolated")
        bw = {m: bandwidths(_select(branches, method=m, amplitude_Nm=a), exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz) for m in METHODS}
        t2 = _select(table2, amplitude_Nm=a)
        paper = {m: float(t2["paper_Hz"][t2["model"] == m][0]) for m in ("physical", "describing_function")}
        rows.append(dict(a=a, static=static, bw=bw, paper=paper))
    text = report(params, amps, found, rows, branches, points)
    bw = {"amplitude_Nm": [], "method": [], "guaranteed_Hz": [], "best_case_Hz": []}
    for r in rows:
        for m in METHODS:
            for k, v in zip(bw, (r["a"], m) + r["bw"][m]):
                bw[k].append(v)
    return {"folds.csv": folds_csv, "bandwidth.csv": stage.csv_text({k: np.array(v) for k, v in bw.items()}), "nfr.md": text}


def report(params, amps, found, rows, branches, points):
    exp = params.experiment
    L = [
        "# The steady-state frequency response: jumps, hysteresis, bandwidth",
        "",
        f"Written by `make` from `nfr_branches.csv`, `stepped_sweeps.csv`, `stepped_jumps.csv`, `fa_phs.csv`, `fa_dfs.csv` and `table2.csv` (params: `{params.source}`); every number below is computed from those files. Beyond the paper: its DF model fixes A from the static torque (eq. nr) and its gains come from short runs from rest; here the steady states themselves are computed, every branch of them, with their stability.",
        "",
        "## The bandwidth at each amplitude",
        "",
        "The NSEE hardens, so around its resonance the steady state is multi-valued: a resonant branch that an up-sweep follows to its jump-down fold, and a non-resonant one that a down-sweep follows to its jump-up fold. Which the actuator is on depends on its history. Two frequencies therefore bound its 0 dB bandwidth, read off the stable branches of the multi-harmonic balance of the exact model (the reference):",
        "",
        "- **guaranteed**: up to it, every stable steady state transmits at least the input torque amplitude (0 dB), whatever the history. This is the bandwidth to design a controller for.",
        "- **best case**: the highest frequency at which some stable steady state still does; reached only by approaching from below, undisturbed.",
        "",
        f"Frequencies in Hz, read on a {BANDWIDTH_STEP_HZ:g} Hz grid. The paper's static-A DF column is the 0 dB crossing of the steady state of its DF model (eq. df at A from eq. nr, i.e. the linear eq. lpv), interpolated on the finest sweep grid.",
        "",
        "| A_tau [N m] | Table II (paper's actuator), physical | Table II, DF | paper's static-A DF | guaranteed | best case | hysteresis band (folds) | DF balance, exact law: guaranteed / best |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r, a in zip(rows, amps):
        g, b = r["bw"]["multiharmonic"]
        down, up = found[a, "multiharmonic"]
        gx, bx = r["bw"]["df_exact"]
        L.append(
            f"| {a:g} | {r['paper']['physical']:g} | {r['paper']['describing_function']:g} | {_fmt(r['static'])} | **{_fmt(g)}** | {_fmt(b)} | {_fmt(up)}-{_fmt(down)} | {_fmt(gx)} / {_fmt(bx)} |"
        )
    g_all = np.array([r["bw"]["multiharmonic"][0] for r in rows])
    b_all = np.array([r["bw"]["multiharmonic"][1] for r in rows])
    static = np.array([r["static"] for r in rows])
    paper_df = np.array([r["paper"]["describing_function"] for r in rows])
    L += [
        "",
        f"Against the guaranteed bandwidth, the paper's static-A DF is off by {_span(static - g_all)} Hz and Table II's DF row by {_span(paper_df - g_all)} Hz; against the best case, by {_span(static - b_all)} Hz and {_span(paper_df - b_all)} Hz. The hysteresis band is {_span(b_all - g_all)} Hz wide.",
        "",
        "## Folds and jumps, every method",
        "",
        "`folds.csv`: jump-down / jump-up [Hz]. Balances: the saddle-node folds of the main resonance. Stepped sweeps: the middle of the "
        f"{exp.stepped_sweep_refine_Hz:g} Hz step in which the sweep jumped (steps of {exp.stepped_sweep_step_Hz:g} Hz, located by bisection). From rest: the middle of the finest grid step across which the from-rest steady state drops.",
        "",
        "| A_tau [N m] | " + " | ".join(FOLD_METHODS) + " |",
        "|---|" + "---|" * len(FOLD_METHODS),
    ]
    for a in amps:
        cells = []
        for m in FOLD_METHODS:
            d, u = found[a, m]
            cells.append(" / ".join(_fmt(x) for x in (d, u) if np.isfinite(x)) or "-")
        L.append(f"| {a:g} | " + " | ".join(cells) + " |")
    ref_d = np.array([found[a, "multiharmonic"][0] for a in amps])
    ref_u = np.array([found[a, "multiharmonic"][1] for a in amps])
    L += ["", "Deviation from the multi-harmonic balance's folds [Hz] (min to max over the amplitudes):", ""]
    for m, (d, u) in {
        "df_maclaurin": ([found[a, "df_maclaurin"][0] for a in amps], [found[a, "df_maclaurin"][1] for a in amps]),
        "df_exact": ([found[a, "df_exact"][0] for a in amps], [found[a, "df_exact"][1] for a in amps]),
        "sweep_up / sweep_down": ([found[a, "sweep_up"][0] for a in amps], [found[a, "sweep_down"][1] for a in amps]),
        "from_rest": ([found[a, "from_rest"][0] for a in amps], [math.nan] * len(amps)),
    }.items():
        L.append(f"- {m}: jump-down {_span(np.array(d) - ref_d)}, jump-up {_span(np.array(u) - ref_u)}")
    L += [
        "",
        _comparison(params, amps, found, rows, branches),
        "",
        "## Where the higher harmonics matter",
        "",
    ]
    for a in amps:
        hb = _select(branches, method="multiharmonic", amplitude_Nm=a)
        many = hb["freq_Hz"][hb["harmonics"] >= 8]
        unstable = _unfolded_instability(hb)
        line = f"- +-{a:g} N m: up to {int(hb['harmonics'].max())} odd harmonics (at {_fmt(float(hb['freq_Hz'][np.argmax(hb['harmonics'])]))} Hz); 8 or more below {_fmt(float(many.max()) if many.size else math.nan)} Hz"
        extra = [f for f in found_all_folds(hb) if not np.isclose(f, found[a, "multiharmonic"][0]) and not np.isclose(f, found[a, "multiharmonic"][1])]
        if extra:
            line += f"; further folds at {', '.join(_fmt(f) for f in extra)} Hz: a small hysteresis loop of its own below the resonance, where the response's higher harmonics resonate"
        for lo, hi, mu in unstable:
            kind = "symmetry-breaking: the orbit with half-wave symmetry gives way to one with a mean offset and even harmonics" if mu > 0 else "period doubling"
            line += f"; unstable without a fold over {_fmt(lo)}-{_fmt(hi)} Hz (a Floquet multiplier up to {mu:+.2f}: {kind})"
        L.append(line + ".")
    L += [
        "",
        "The NSEE has no stiffness at theta = 0, so below the resonance each zero crossing of theta rings: the periodic orbit carries harmonics up to the natural frequency of the stiffened spring, which the one-harmonic DF cannot represent (the paper's \"higher frequency oscillation\"). At the resonance a handful of harmonics suffice.",
        "",
        "## Checks",
        "",
    ]
    for m in METHODS:
        c = _select(branches, method=m)
        L.append(f"- {m}: {c['freq_Hz'].size} branch points, largest residual {np.nanmax(c['residual']):.2e} (relative to A_tau)" + (f", largest omitted harmonic {np.nanmax(c['omitted']):.2e} A_tau" if m == "multiharmonic" else ""))
    settled = points["settled"] == "true"
    L.append(f"- stepped sweeps: {points['freq_Hz'].size} steps, {int(settled.sum())} with a gain settled to stepped_sweep_settle_rtol = {exp.stepped_sweep_settle_rtol:g}, the others stopped at the dwell limit ({exp.stepped_sweep_dwell_max_s:g} s).")
    return "\n".join(L) + "\n"


def _comparison(params, amps, found, rows, branches):
    """What the fold table shows, in measured numbers."""
    ref = {a: found[a, "multiharmonic"] for a in amps}
    exact = max(abs(found[a, "df_exact"][k] - ref[a][k]) for a in amps for k in (0, 1))
    sweeps = max(abs(found[a, "sweep_up"][0] - ref[a][0]) for a in amps), max(abs(found[a, "sweep_down"][1] - ref[a][1]) for a in amps)
    top = amps[-1]
    mac = _select(branches, method="df_maclaurin", amplitude_Nm=top)
    A_fold = float(mac["deflection_rad"][(mac["fold"] == "jump_down")][np.argmax(mac["gain_dB"][mac["fold"] == "jump_down"])])
    ratio = float(describing_function(params.nsee, A_fold, "maclaurin") / describing_function(params.nsee, np.array([A_fold]), "exact")[0]) - 1
    inside_rest = sum(ref[a][1] <= found[a, "from_rest"][0] <= ref[a][0] for a in amps)
    inside_paper = sum(ref[a][1] <= r["paper"]["physical"] <= ref[a][0] for a, r in zip(amps, rows))
    return (
        f"The one-harmonic balance with the exact law's DF puts every fold within {exact:.2f} Hz of the multi-harmonic balance's. With the Maclaurin law's closed-form DF (eq. df) the jump-down fold is {found[top, 'df_maclaurin'][0] - ref[top][0]:+.2f} Hz off at +-{top:g} N m: its resonant branch reaches A = {A_fold:.3f} rad there, where N_tau of eq. (df) exceeds the exact law's DF by {100 * ratio:.1f} % (`paper_figs/dfaccuracy`). "
        f"The stepped sweeps of the time-domain model jump within {sweeps[0]:.2f} Hz (up) and {sweeps[1]:.2f} Hz (down) of the folds, at {params.experiment.stepped_sweep_refine_Hz:g} Hz resolution: the hysteresis is measured, not only predicted. "
        f"From rest, the steady state falls off the resonant branch inside the hysteresis band at {inside_rest} of {len(amps)} amplitudes; Table II's physical crossings lie inside it at {inside_paper} of {len(amps)}."
    )


def found_all_folds(branch):
    return [float(f) for f in branch["freq_Hz"][branch["fold"] != ""]]


def _unfolded_instability(branch):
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


def _span(x):
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return "-"
    lo, hi = x.min(), x.max()
    return f"{lo:+.2f}" if np.isclose(lo, hi) else f"{lo:+.2f} to {hi:+.2f}"


if __name__ == "__main__":
    stage.main(build)
