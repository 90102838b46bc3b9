"""nfr.md, the steady-state report: prose and tables from the numbers the stage computed.

pipeline.stages.steady_state computes the folds and bandwidths
(pipeline.solvers.bandwidth) and hands them here with its input tables;
``markdown`` writes the report: which frequency to call the bandwidth at
each amplitude, the hysteresis band, what lies outside the computed range,
every method's folds, the orbit families, the backbones. Not a stage: it
writes no file of its own.
"""

import math

import numpy as np

from pipeline.build.markdown import fixed
from pipeline.model.describing_function import describing_function
from pipeline.model.result_names import BRANCH_METHODS, POINT_STATUSES
from pipeline.solvers.bandwidth import (
    BANDWIDTH_STEP_HZ,
    FOLD_METHODS,
    SETTLED_GAP_DB,
    STATUSES,
    found_all_folds,
    select_rows,
    settled_on_branches,
    torque_peak_limits,
    unfolded_instability,
)
from pipeline.solvers.simulate import CASE_STATUSES
from pipeline.stages.orbit_families_report import asymmetric_section, over_every_family_section, subharmonic_section


def _cell(value, exp, digits=2):
    """A (value, status) pair as a table cell: the number, or where it lies."""
    x, status = value
    if status == "found":
        return fixed(x, digits)
    if status == "torque_peak":
        return f"{fixed(x, digits)} (torque peak)" if np.isfinite(x) else "torque peak"
    if status == "above_range":
        return f"> {exp.sweep_freq_max_Hz:g}"
    if status == "below_range":
        return f"< {exp.sweep_freq_min_Hz:g}"
    return {
        "none_in_range": "none",
        "not_applicable": "",
        "not_found": "not found",
        "no_stable_state": "no stable state",
    }[status]


def _agreement(params, branches, asym, bifurcations, points, phs, drift):
    """Lines: do the time-domain steady states agree with the harmonic balance, and why not where not."""
    exp = params.experiment
    L = [
        "## The time domain against the harmonic balance",
        "",
        "Each stepped-sweep step and each from-rest run (finest grid) that settled on a period-1 orbit (a step: its gain and its mean deflection repeat over three windows of its period, "
        f"to stepped_sweep_settle_rtol = {exp.stepped_sweep_settle_rtol:g}; a run: its state repeats after one period to settle_rtol = {exp.settle_rtol:g}, as the run reached it or as Newton on the period map solved for it once the run neared it, `shooting_periods` in `fa_phs.csv`) against the stable branches of the harmonic balance at its "
        f"frequency (or within the {exp.stepped_sweep_refine_Hz:g} Hz a sweep locates a fold to; a branch's stable orbits begin at its located bifurcation, between two of its points): the symmetric branch's, else an asymmetric family's (below); a state within {SETTLED_GAP_DB:g} dB of one lies on it. The gaps are the largest over the states on each. How many did not settle and why (`status` in `stepped_sweeps.csv` and `fa_phs.csv`: a `drifting` case's gain "
        "repeats while its mean deflection still moves):",
        "",
        "| A_tau [N m] | settled steps: on symmetric / asymmetric / none | from rest: on symmetric / asymmetric / none | largest gap: symmetric / asymmetric [dB] | drifting | subharmonic | unsettled | past the torque peak | from rest: drifting / unsettled of the finest grid |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    fine = phs["grid_step_Hz"] == phs["grid_step_Hz"].min()
    for a in exp.torque_amplitudes_Nm:
        st = select_rows(points, amplitude_Nm=a)
        rest = select_rows({k: v[fine] for k, v in phs.items()}, amplitude_Nm=a)
        cells, gaps = [], {"symmetric": [], "asymmetric": []}
        for table, gain, tol in (
            (st, "gain_dB", exp.stepped_sweep_refine_Hz),
            (rest, "gain_steady_dB", 1e-9 * exp.sweep_freq_max_Hz),
        ):  # rounding: the range's ends
            on = (table["status"] == "settled") & (table["steady_periods"] == 1)
            kinds, gap = settled_on_branches(
                branches, asym, bifurcations, a, table["freq_Hz"][on], table[gain][on], tol
            )
            cells.append(" / ".join(str(kinds.count(k)) for k in ("symmetric", "asymmetric", "none")))
            for k, g in zip(kinds, gap):
                if k in gaps:
                    gaps[k].append(g)
        counts = [
            int(np.sum(st["status"] == k)) for k in ("drifting", "subharmonic", "unsettled", "beyond_torque_peak")
        ]
        worst = " / ".join(fixed(max(v), 3) if v else "-" for v in gaps.values())
        L.append(
            f"| {a:g} | {cells[0]} | {cells[1]} | {worst} | {counts[0]} | {counts[1]} | {counts[2]} | {counts[3]} | {int(np.sum(rest['status'] == 'drifting'))} / {int(np.sum(rest['status'] == 'unsettled'))} of {rest['status'].size} |"
        )
    L.append("")
    # the orbits the harmonic balance does not follow, where the from-rest runs settle on them
    other = []
    for a in exp.torque_amplitudes_Nm:
        rest = select_rows({k: v[fine] for k, v in phs.items()}, amplitude_Nm=a)
        sub = rest["status"] == "subharmonic"
        for P in sorted(set(rest["steady_periods"][sub].astype(int))):
            f = np.sort(rest["freq_Hz"][sub & (rest["steady_periods"] == P)])
            other.append(
                f"+-{a:g} N m: {f.size} frequencies within {f[0]:.1f}-{f[-1]:.1f} Hz repeat after {P} input periods"
            )
    if other:
        L += [
            "Orbits that repeat after more than one input period, where the from-rest runs settle on them: "
            + "; ".join(other)
            + ". Their families are continued under Subharmonic families below.",
            "",
        ]
    if drift["t_s"].size:
        a, f = float(drift["amplitude_Nm"][0]), float(drift["freq_Hz"][0])
        t, m, g = drift["t_s"], np.abs(drift["mean_rad"]), drift["gain_dB"]
        late = t >= t[-1] / 2
        rate = -float(np.polyfit(t[late], np.log(m[late]), 1)[0])
        hb = select_rows(branches, method="multiharmonic", amplitude_Nm=a)
        at = int(np.argmin(np.abs(hb["freq_Hz"] - f))) if hb["freq_Hz"].size else None
        sentence = (
            f"Why the stepped sweeps drift: at +-{a:g} N m the up-sweep ends at {f:g} Hz drifting. Continued from its final state for "
            f"{t[-1]:g} s with nothing changed (`stepped_drift.csv`), its mean deflection falls from {m[0]:.2e} to {m[-1]:.2e} rad and its gain "
            f"from {g[0]:.1f} to {g[-1]:.1f} dB"
        )
        if at is not None:
            k_m = float(hb["mean_stiffness_Nm_per_rad"][at])
            predicted = k_m / params.actuator.D_act
            sentence += (
                f", towards the harmonic balance's {hb['gain_dB'][at]:.1f} dB there. Its offset decays at {rate:.3f} /s over the last half; the symmetric orbit "
                f"restores a mean offset with the tangent stiffness averaged along it, k_m = {k_m:.3g} N m/rad, so at the rate k_m / D_act = {predicted:.3f} /s "
                f"(a time constant of {1 / predicted:.3g} s) once the offset is small against the orbit. The NSEE has no stiffness at theta = 0: "
                "every frequency step and every start from rest leaves an offset that the small orbit restores this slowly, and its mean torque dominates the RMS gain of a small response. "
                "So the harmonic balance's orbit is the steady state, and a drifting gain is a transient's, not a second steady state."
            )
        L += [sentence + "", ""]
    return L


def _report(params, amps, found, rows, branches, pieces, points, bifurcations, agreement):
    return (
        "\n".join(
            _bandwidth_section(params, amps, found, rows)
            + _outside(params, amps, found, rows, pieces)
            + agreement
            + _folds_section(params, amps, found)
            + ["", _comparison(params, amps, found, rows, branches), ""]
            + _harmonics_section(amps, found, branches)
            + _checks_section(params, branches, points, bifurcations)
        )
        + "\n"
    )


def _bandwidth_section(params, amps, found, rows):
    """The bandwidth at each amplitude: the table, and how far the static-A DF and Table II are from it."""
    exp = params.experiment
    L = [
        "# The steady-state frequency response: jumps, hysteresis, bandwidth",
        "",
        f"Written by `make` from `nfr_branches.csv`, `nfr_pieces.csv`, `stepped_sweeps.csv`, `stepped_jumps.csv`, `fa_phs.csv`, `fa_dfs.csv`, `table2.csv`, `backbones.csv`, `fold_curves.csv`, `bandwidth_curves.csv`, `bifurcations.csv`, `subharmonics.csv`, `subharmonic_ranges.csv`, `asymmetric.csv` and `asymmetric_ranges.csv` (params: `{params.source}`); every number below is computed from those files. Beyond the paper: its DF model fixes A from the static torque (eq. nr) and its gains come from short runs from rest; here the steady states themselves are computed, every branch of them, with their stability.",
        "",
        *_abstract(params, amps, found, rows),
        "## The bandwidth at each amplitude",
        "",
        "The NSEE hardens, so around its resonance the steady state is multi-valued: a resonant branch that an up-sweep follows to its jump-down fold, and a non-resonant one that a down-sweep follows to its jump-up fold. Which the actuator is on depends on its history. Two frequencies therefore bound its 0 dB bandwidth, read off the stable branches of the multi-harmonic balance of the exact model (the reference):",
        "",
        "- **guaranteed**: up to it, every stable symmetric period-1 steady state (the primary orbits: half-wave symmetric, at the input period) transmits at least the input torque amplitude (0 dB), whatever the history among them. The other orbit families found (the asymmetric ones born where the symmetric orbit loses stability, the subharmonic ones the runs from rest reach) are checked against it below, under Over every family found; this is the bandwidth to design a controller for.",
        "- **best case**: the highest frequency at which some stable steady state still does; reached only by approaching from below, undisturbed.",
        "",
        f"Frequencies in Hz, read on a {BANDWIDTH_STEP_HZ:g} Hz grid over the sweep range {exp.sweep_freq_min_Hz:g}-{exp.sweep_freq_max_Hz:g} Hz (`> {exp.sweep_freq_max_Hz:g}`: above it; `torque peak`: see below). The paper's static-A DF column is the 0 dB crossing of the steady state of its DF model (eq. df at A from eq. nr, i.e. the linear eq. lpv), interpolated on the finest sweep grid.",
        "",
        "| A_tau [N m] | Table II (paper's actuator), physical | Table II, DF | paper's static-A DF | guaranteed | best case | hysteresis band (folds) | DF balance, exact law: guaranteed / best |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r, a in zip(rows, amps):
        g, b = r["bw"]["multiharmonic"]
        down, up = found[a, "multiharmonic"]
        band = f"{_cell(up, exp)}-{_cell(down, exp)}" if down[1] == "found" or up[1] == "found" else _cell(down, exp)
        gx, bx = r["bw"]["df_exact"]
        L.append(
            f"| {a:g} | {fixed(r['paper']['physical'], 0)} | {fixed(r['paper']['describing_function'], 0)} | {_cell(_crossing_cell(r['static']), exp)} | **{_cell(g, exp)}** | {_cell(b, exp)} | {band} | {_cell(gx, exp)} / {_cell(bx, exp)} |"
        )
    g_all = np.array([r["bw"]["multiharmonic"][0][0] for r in rows])
    b_all = np.array([r["bw"]["multiharmonic"][1][0] for r in rows])
    static = np.array([r["static"][0] for r in rows])
    paper_df = np.array([r["paper"]["describing_function"] for r in rows])
    L += [
        "",
        f"Against the guaranteed bandwidth, the paper's static-A DF is off by {_span(static - g_all)} Hz and Table II's DF row by {_span(paper_df - g_all)} Hz; against the best case, by {_span(static - b_all)} Hz and {_span(paper_df - b_all)} Hz. The hysteresis band is {_span(b_all - g_all)} Hz wide (over the amplitudes where both bounds lie in the sweep range).",
        "",
    ]
    return L


def _abstract(params, amps, found, rows):
    """Three to five lines in plain words at the largest amplitude: the two bandwidths, the hysteresis band, the paper's DF against them."""
    exp = params.experiment
    a = max(amps)
    r = rows[list(amps).index(a)]
    (g, b), (down, up) = r["bw"]["multiharmonic"], found[a, "multiharmonic"]
    L = [
        f"**In short, at +-{a:g} N m** (the largest amplitude; the exact model's harmonic balance): the actuator transmits at least "
        f"its input torque up to **{_cell(g, exp)} Hz** whatever its history (the guaranteed 0 dB bandwidth), and up to {_cell(b, exp)} Hz "
        "at best, approached from below."
    ]
    found_folds = [name for name, f in (("jump-up", up), ("jump-down", down)) if f[1] == "found"]
    if len(found_folds) == 2:
        L.append(
            f"Between its folds, {_cell(up, exp)}-{_cell(down, exp)} Hz, two stable steady states coexist: the response is hysteretic there."
        )
    elif found_folds:
        here, other = (up, down) if found_folds == ["jump-up"] else (down, up)
        L.append(
            f"Its main resonance has its {found_folds[0]} fold at {_cell(here, exp)} Hz, and the other fold none in range "
            f"({STATUSES[other[1]]}): the response is hysteretic beyond that fold, further than the sweep range shows."
        )
    else:
        L.append(
            f"Its main resonance has no fold inside {exp.sweep_freq_min_Hz:g}-{exp.sweep_freq_max_Hz:g} Hz "
            f"(jump-up: {STATUSES[up[1]]}; jump-down: {STATUSES[down[1]]})."
        )
    static, gx = r["static"][0], g[0]
    if np.isfinite(static) and np.isfinite(gx):
        L.append(
            f"The paper's DF model (eq. df at the static A of eq. nr) puts the 0 dB crossing at {static:.2f} Hz, {static - gx:+.2f} Hz from the guaranteed bandwidth"
            + (
                f"; Table II's DF row prints {r['paper']['describing_function']:.0f} Hz."
                if np.isfinite(r["paper"]["describing_function"])
                else "."
            )
        )
    g_all = np.array([x["bw"]["multiharmonic"][0][0] for x in rows])
    held = np.isfinite(g_all)
    if held.any():
        L.append(
            f"Over the {len(amps)} amplitudes the guaranteed bandwidth is found at {int(held.sum())}, from {np.nanmin(g_all):.2f} to {np.nanmax(g_all):.2f} Hz; the sections below give every amplitude, every method and every orbit family."
        )
    return [" ".join(L), ""]


def _folds_section(params, amps, found):
    """Every method's folds and jumps, and their deviation from the multi-harmonic balance's."""
    exp = params.experiment
    L = [
        "## Folds and jumps, every method",
        "",
        "`folds.csv`: jump-down / jump-up [Hz]. Balances: the saddle-node folds of the main resonance. Stepped sweeps: the middle of the "
        f"{exp.stepped_sweep_refine_Hz:g} Hz step in which the sweep jumped (steps of {exp.stepped_sweep_step_Hz:g} Hz, located by bisection). From rest: the middle of the finest grid step across which the from-rest steady state drops. `none`: no fold or jump inside the sweep range.",
        "",
        "| A_tau [N m] | " + " | ".join(FOLD_METHODS) + " |",
        "|---|" + "---|" * len(FOLD_METHODS),
    ]
    for a in amps:
        cells = []
        for m in FOLD_METHODS:
            cells.append(" / ".join(c for c in (_cell(v, exp) for v in found[a, m]) if c))
        L.append(f"| {a:g} | " + " | ".join(cells) + " |")
    ref_d = np.array([found[a, "multiharmonic"][0][0] for a in amps])
    ref_u = np.array([found[a, "multiharmonic"][1][0] for a in amps])
    L += [
        "",
        "Deviation from the multi-harmonic balance's folds [Hz] (min to max over the amplitudes where both are found):",
        "",
    ]
    for m, (d, u) in {
        "df_maclaurin": (
            [found[a, "df_maclaurin"][0][0] for a in amps],
            [found[a, "df_maclaurin"][1][0] for a in amps],
        ),
        "df_exact": ([found[a, "df_exact"][0][0] for a in amps], [found[a, "df_exact"][1][0] for a in amps]),
        "sweep_up / sweep_down": (
            [found[a, "sweep_up"][0][0] for a in amps],
            [found[a, "sweep_down"][1][0] for a in amps],
        ),
        "from_rest": ([found[a, "from_rest"][0][0] for a in amps], [math.nan] * len(amps)),
    }.items():
        L.append(f"- {m}: jump-down {_span(np.array(d) - ref_d)}, jump-up {_span(np.array(u) - ref_u)}")
    return L


def _harmonics_section(amps, found, branches):
    """Per amplitude: how many harmonics the orbits need, the folds away from the main resonance, the unstable runs."""
    L = [
        "## Where the higher harmonics matter",
        "",
    ]
    for a in amps:
        hb = select_rows(branches, method="multiharmonic", amplitude_Nm=a)
        if not hb["freq_Hz"].size:
            L.append(f"- +-{a:g} N m: no harmonic balance branch (see above).")
            continue
        many = hb["freq_Hz"][hb["harmonics"] >= 8]
        unstable = unfolded_instability(hb)
        line = f"- +-{a:g} N m: up to {int(hb['harmonics'].max())} odd harmonics (at {fixed(float(hb['freq_Hz'][np.argmax(hb['harmonics'])]))} Hz); 8 or more below {fixed(float(many.max()) if many.size else math.nan)} Hz"
        main = [v[0] for v in found[a, "multiharmonic"] if v[1] == "found"]
        extra = [f for f in found_all_folds(hb) if not any(np.isclose(f, x) for x in main)]
        if extra:
            line += f"; further folds at {', '.join(fixed(f) for f in extra)} Hz: hysteresis loops of their own away from the main resonance, where the response's higher harmonics resonate"
        for lo, hi, mu in unstable:
            kind = (
                "symmetry-breaking: the orbit with half-wave symmetry gives way to one with a mean offset and even harmonics"
                if mu > 0
                else "period doubling"
            )
            line += f"; unstable without a fold over {fixed(lo)}-{fixed(hi)} Hz (a Floquet multiplier up to {mu:+.2f}: {kind})"
        L.append(line + ".")
    return L + [
        "",
        'The NSEE has no stiffness at theta = 0, so below the resonance each zero crossing of theta rings: the periodic orbit carries harmonics up to the natural frequency of the stiffened spring, which the one-harmonic DF cannot represent (the paper\'s "higher frequency oscillation"). At the resonance a handful of harmonics suffice.',
        "",
    ]


def _checks_section(params, branches, points, bifurcations):
    """The residuals and statuses of every branch, the bifurcations' check and the stepped sweeps' settling."""
    exp = params.experiment
    L = ["## Checks", ""]
    for m in BRANCH_METHODS:
        c = select_rows(branches, method=m)
        counts = ", ".join(f"{int(np.sum(c['status'] == k))} {k}" for k in POINT_STATUSES if np.any(c["status"] == k))
        worst = f", largest residual {np.nanmax(c['residual']):.2e} (relative to A_tau)" if c["residual"].size else ""
        omitted = (
            f", largest omitted harmonic {np.nanmax(c['omitted']):.2e} A_tau"
            if m == "multiharmonic" and c["omitted"].size
            else ""
        )
        L.append(f"- {m}: {c['freq_Hz'].size} branch points ({counts or 'none'}){worst}{omitted}.")
    L.append(_bifurcation_check(bifurcations))
    settled = points["settled"] == "true"
    states = ", ".join(
        f"{int(np.sum(points['status'] == k))} {k}" for k in CASE_STATUSES if np.any(points["status"] == k)
    )
    L.append(
        f"- stepped sweeps: {points['freq_Hz'].size} steps ({states}); {int(settled.sum())} with a gain settled to stepped_sweep_settle_rtol = {exp.stepped_sweep_settle_rtol:g}, the others stopped at the dwell limit ({exp.stepped_sweep_dwell_max_s:g} s)."
    )
    rest = int(np.sum(points["start"] == "rest"))
    if rest:
        L.append(
            f"- {rest} stepped sweeps started from rest: the DF balance's branch does not reach their first frequency inside the static range."
        )
    return L


def _bifurcation_check(b):
    """The Checks line on bifurcations.csv: shooting against the harmonic balance's multipliers."""
    if not b["kind"].size:
        return "- bifurcations.csv: no bifurcation point on any multi-harmonic branch."
    kinds = ", ".join(f"{int(np.sum(b['kind'] == k))} {k}" for k in sorted(set(b["kind"])))
    states = ", ".join(f"{int(np.sum(b['status'] == k))} {k}" for k in sorted(set(b["status"])))
    return f"- bifurcations.csv: {b['kind'].size} bifurcation points ({kinds}); the critical Floquet multiplier by shooting (DOP853 on the exact model) against the harmonic balance's: {states}, largest difference {np.max(np.abs(b['difference'])):.1e} (tolerance 1e-5); the balance's orbits close in the exact model to {np.max(b['closure']):.1e}."


def _onset(folds, curves):
    """The section on where hysteresis and a 0 dB crossing begin, from the continuous curves."""
    L = [
        "## Where hysteresis begins: the folds and bandwidths over every amplitude",
        "",
        "`fold_curves.csv` follows the resonance's folds continuously in torque amplitude (the DF balances in closed form, the multi-harmonic balance by two-parameter continuation); `bandwidth_curves.csv` gives the guaranteed and best-case bandwidths as curves from 1e-3 of the largest amplitude up to it. Where the two folds meet (the cusp) the resonance's hysteresis band closes: below that amplitude its response is single-valued and the two bandwidths coincide (the folds of the superharmonic resonances, where there are any, are listed under the higher harmonics below).",
        "",
        "| balance | cusp: A_tau [N m] | at [Hz] | 0 dB crossing from A_tau [N m] | band at the largest amplitude [Hz] |",
        "|---|---|---|---|---|",
    ]
    for m in BRANCH_METHODS:
        c = select_rows(folds, method=m)
        cusp = np.flatnonzero(c["kind"] == "cusp")
        k = select_rows(curves, method=m)
        found = np.flatnonzero(k["zero_db_status"] == "found")
        onset = f"{k['amplitude_Nm'][found[0]]:.3g} (grid)" if found.size else "none"
        top = np.argmax(k["amplitude_Nm"])
        band = k["best_case_Hz"][top] - k["guaranteed_Hz"][top]
        if cusp.size:
            i = cusp[np.argmin(c["amplitude_Nm"][cusp])]
            L.append(f"| {m} | {c['amplitude_Nm'][i]:.4g} | {c['freq_Hz'][i]:.3f} | {onset} | {fixed(band)} |")
        else:
            L.append(f"| {m} | none found ({', '.join(sorted(set(c['status'])))}) | | {onset} | {fixed(band)} |")
    return L + [
        "",
        "Below the 0 dB onset the gain never rises above 0 dB and falls back (`no_crossing`), or the crossing was not traced there (`above_range`, `not_traced`: `bandwidth_curves.csv`'s statuses).",
        "",
    ]


def _backbones(bb):
    """The section on the backbone curves (backbones.csv): the free orbit's frequency, exact and by each model."""
    ok = (bb["status"] == "ok") & (bb["exact_status"] == "ok")
    exact, df, paper_df = bb["freq_exact_Hz"], bb["freq_df_exact_Hz"], bb["freq_paper_df_Hz"]
    grid = ok & (bb["point"] == "grid")
    L = [
        "## Backbone curves",
        "",
        "`backbones.csv`: the frequency of the undamped free orbit against its amplitude, over the static range: exact (quadrature of the energy integral), by harmonic balance of the exact law, and by the describing function sqrt(N(A)/J), which is the paper's natural frequency at the deflection A. The forced resonance bends along it.",
        "",
    ]
    if not grid.any():
        return L + ["No free orbit was computed to its tolerances (`status`, `exact_status`).", ""]
    gap = np.abs(bb["freq_hb_Hz"][ok] / exact[ok] - 1)
    small, peak = np.flatnonzero(grid)[0], np.flatnonzero(grid)[-1]
    L += [
        f"- The harmonic balance agrees with the exact backbone to {gap.max():.1e} (relative), over {int(ok.sum())} amplitudes.",
        f"- The exact law's DF is {100 * (df[small] / exact[small] - 1):+.2f} % off at the smallest amplitude ({bb['deflection_rad'][small]:.3g} rad, where the law is cubic and the one-harmonic balance of a cubic oscillator is 2.2 % high) and {100 * (df[peak] / exact[peak] - 1):+.2f} % at the torque-peak deflection ({bb['deflection_rad'][peak]:.3g} rad).",
        "",
        "At the static deflection of each torque amplitude (eq. nr, the paper's inversion law), the paper's natural frequency (eq. df) against the exact free orbit of that amplitude:",
        "",
        "| A_tau [N m] | A [rad] | paper's DF [Hz] | exact law's DF [Hz] | exact free orbit [Hz] | paper's DF off by |",
        "|---|---|---|---|---|---|",
    ]
    for i in np.flatnonzero(bb["point"] == "params"):
        off = (
            f"{100 * (paper_df[i] / exact[i] - 1):+.1f} %"
            if ok[i]
            else f"not computed ({bb['status'][i]}, {bb['exact_status'][i]})"
        )
        L.append(
            f"| {bb['static_torque_Nm'][i]:.3g} | {bb['deflection_rad'][i]:.4f} | {paper_df[i]:.2f} | {df[i]:.2f} | {exact[i]:.2f} | {off} |"
        )
    return L + [""]


def _crossing_cell(value):
    """A crossing (value, pipeline.solvers.crossings status) as a (value, STATUSES key) pair."""
    x, status = value
    return x, {"found": "found", "above_range": "above_range", "below_throughout": "below_range"}[status]


def _outside(params, amps, found, rows, pieces):
    """The section saying in words what lies outside the computed range, and what to change."""
    exp = params.experiment
    lines = []
    peak = params.nsee.peak_deflection
    for a in amps:
        says = []
        hb = select_rows(pieces, method="multiharmonic", amplitude_Nm=a)
        limits = torque_peak_limits(hb)
        if limits.size:
            says.append(
                f"the harmonic balance's steady state reaches the torque-peak deflection {peak:.3g} rad at {', '.join(fixed(x) for x in limits)} Hz: "
                "past it the NSEE softens and the bars can snap through, so the resonance and its folds are not in the static range; "
                "more damping, a stiffer NSEE or a smaller torque amplitude keep it inside"
            )
        missing = hb["note"][hb["note"] != ""]
        if missing.size:
            says.append(f"the harmonic balance did not start everywhere ({missing[0]})")
        if np.any(hb["from_end"] == "not_found"):
            says.append("no harmonic balance branch was found")
        for label, k in (("guaranteed bandwidth", 0), ("best-case bandwidth", 1)):
            x, status = rows[amps.index(a)]["bw"]["multiharmonic"][k]
            if status == "above_range":
                says.append(f"the {label} lies above {exp.sweep_freq_max_Hz:g} Hz: raise experiment.sweep_freq_max_Hz")
            elif status == "below_range":
                says.append(f"the {label} lies below {exp.sweep_freq_min_Hz:g} Hz: lower experiment.sweep_freq_min_Hz")
        for label, (x, status) in zip(("jump-down fold", "jump-up fold"), found[a, "multiharmonic"]):
            if status == "none_in_range":
                df = found[a, "df_exact"][0 if label.startswith("jump-down") else 1]
                hint = (
                    f" (the DF balance of the exact law puts it {STATUSES[df[1]]})"
                    if df[1] in ("above_range", "below_range")
                    else ""
                )
                says.append(f"the harmonic balance has no {label} inside the sweep range{hint}")
        static = rows[amps.index(a)]["static"]
        if static[1] != "found":
            says.append(
                f"the paper's static-A DF has no 0 dB crossing in the sweep range ({static[1].replace('_', ' ')})"
            )
        if says:
            lines.append(f"- +-{a:g} N m: " + "; ".join(says) + ".")
    if not lines:
        return []
    return (
        [
            "## Outside the computed range",
            "",
            "What the sweep range and the NSEE's static range leave out, per amplitude, and what to change (`python -m pipeline.tools.check_params FILE` prints where the DF balance puts the folds and the 0 dB point):",
            "",
        ]
        + lines
        + [""]
    )


def _comparison(params, amps, found, rows, branches):
    """What the fold table shows, in measured numbers."""
    ref = {a: found[a, "multiharmonic"] for a in amps}

    def gap(m, k):
        d = np.array([found[a, m][k][0] - ref[a][k][0] for a in amps])
        d = d[np.isfinite(d)]
        return float(np.max(np.abs(d))) if d.size else math.nan

    exact = np.nanmax([gap("df_exact", 0), gap("df_exact", 1), -1.0])
    sweeps = gap("sweep_up", 0), gap("sweep_down", 1)
    text = []
    if exact >= 0:
        text.append(
            f"The one-harmonic balance with the exact law's DF puts every fold found by both within {exact:.2f} Hz of the multi-harmonic balance's."
        )
    with_fold = [a for a in amps if found[a, "df_maclaurin"][0][1] == "found" and ref[a][0][1] == "found"]
    if with_fold:
        top = with_fold[-1]
        mac = select_rows(branches, method="df_maclaurin", amplitude_Nm=top)
        at = mac["fold"] == "jump_down"
        A_fold = float(mac["deflection_rad"][at][np.argmax(mac["gain_dB"][at])])
        ratio = (
            float(
                describing_function(params.nsee, A_fold, "maclaurin")
                / describing_function(params.nsee, np.array([A_fold]), "exact")[0]
            )
            - 1
        )
        text.append(
            f"With the Maclaurin law's closed-form DF (eq. df) the jump-down fold is {found[top, 'df_maclaurin'][0][0] - ref[top][0][0]:+.2f} Hz off at +-{top:g} N m: its resonant branch reaches A = {A_fold:.3f} rad there, where N_tau of eq. (df) differs from the exact law's DF by {100 * ratio:+.1f} % (`paper_figs/dfaccuracy`)."
        )
    if np.isfinite(sweeps[0]) or np.isfinite(sweeps[1]):
        text.append(
            f"The stepped sweeps of the time-domain model jump within {fixed(sweeps[0])} Hz (up) and {fixed(sweeps[1])} Hz (down) of the folds, at {params.experiment.stepped_sweep_refine_Hz:g} Hz resolution: the hysteresis is measured, not only predicted."
        )
    banded = [a for a in amps if ref[a][0][1] == ref[a][1][1] == "found"]
    if banded:
        inside_rest = sum(ref[a][1][0] <= found[a, "from_rest"][0][0] <= ref[a][0][0] for a in banded)
        text.append(
            f"From rest, the steady state falls off the resonant branch inside the hysteresis band at {inside_rest} of the {len(banded)} amplitudes with both folds in range."
        )
        paper = {a: r["paper"]["physical"] for a, r in zip(amps, rows)}
        if all(np.isfinite(paper[a]) for a in banded):
            inside_paper = sum(ref[a][1][0] <= paper[a] <= ref[a][0][0] for a in banded)
            text.append(f"Table II's physical crossings lie inside it at {inside_paper} of {len(banded)}.")
    return " ".join(text) if text else "No method found a fold inside the sweep range at any amplitude."


def _span(x):
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return "-"
    lo, hi = x.min(), x.max()
    return f"{lo:+.2f}" if np.isclose(lo, hi) else f"{lo:+.2f} to {hi:+.2f}"


def markdown(params, found, rows, tables):
    """nfr.md's text.

    ``found``: {(amplitude, method): (jump-down, jump-up) (Hz, status) pairs};
    ``rows``: per amplitude, its static-A crossing, bandwidths and Table II
    values; ``tables``: {results file name: its columns}, the stage's READS.
    """
    t = tables
    branches, pieces, points = t["nfr_branches.csv"], t["nfr_pieces.csv"], t["stepped_sweeps.csv"]
    asym, asym_ranges = t["asymmetric.csv"], t["asymmetric_ranges.csv"]
    subharmonics, sub_ranges = t["subharmonics.csv"], t["subharmonic_ranges.csv"]
    bifurcations = t["bifurcations.csv"]
    sections = (
        _agreement(params, branches, asym, bifurcations, points, t["fa_phs.csv"], t["stepped_drift.csv"])
        + asymmetric_section(asym, asym_ranges, rows)
        + subharmonic_section(subharmonics, sub_ranges, rows)
        + over_every_family_section(rows, asym, subharmonics, asym_ranges, sub_ranges)
        + _onset(t["fold_curves.csv"], t["bandwidth_curves.csv"])
        + _backbones(t["backbones.csv"])
    )
    amps = params.experiment.torque_amplitudes_Nm
    return _report(params, amps, found, rows, branches, pieces, points, bifurcations, sections)
