"""A study's report: DIR/study.md and its figures, from DIR/study.csv.

What a designer looks at: how likely the design is to meet its target
(the harmonic balance's guaranteed 0 dB bandwidth at the target amplitude,
with a 95 % Wilson interval), how often the response is hysteretic or an
orbit family lowers the guaranteed bandwidth, which varied keys drive the
spread (Spearman rank correlations), what the drive must deliver, and for
a design-space study the Pareto front of compliance (the DF stiffness at the
smallest amplitude, lower is more compliant) against guaranteed bandwidth,
with the optimum the inverse-design CLI finds on the DF balance alone
(pipeline.tools.inverse_design) marked and checked on the harmonic balance.

A bandwidth meets the target where it is found at or above it, or lies above
the sweep range that contains the target; it misses where found below it or
below the range; any other status (torque_peak, not_found, no_stable_state)
leaves it undecided, and undecided draws are counted apart, never as either.
"""

import math
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from pipeline.build import stage
from pipeline.model.params import MM, N_PER_MM, ParamsError, parse
from pipeline.solvers.bandwidth import STATUSES as BANDWIDTH_STATUSES
from pipeline.tools import inverse_design, study_actuator

HB, DF = "multiharmonic", "df_exact"
# The abstract names a key as what drives the spread only past both: a weak or chance correlation is said to be one.
RHO_NOTABLE, P_NOTABLE = 0.3, 0.01
Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile
BLUE, ORANGE, SKY, GREEN, VERMILLION, PURPLE = "#0072B2", "#E69F00", "#56B4E9", "#009E73", "#D55E00", "#CC79A7"
NSEE_KEYS = {"nsee.n_springs": "n", "nsee.k_s_N_per_mm": "k_s", "nsee.R_mm": "R", "nsee.r_mm": "r"}


def written(study):
    """The files ``write`` writes besides study.csv."""
    figures = ["study_bandwidth", "study_sensitivity"] + (["study_pareto"] if study.kind != "tolerance" else [])
    return ["study.md"] + [f"{f}.{ext}" for f in figures for ext in ("pdf", "png")]


def wilson(k, n):
    """(low, high) of the 95 % Wilson score interval of k successes in n trials."""
    if n == 0:
        return math.nan, math.nan
    p, z2 = k / n, Z95**2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def verdicts(table, method, amplitude, target_hz, f_range):
    """Per row: True (meets the target), False (misses it) or None (undecided), on ``method`` at ``amplitude``.

    ``f_range``: the sweep range (f_min, f_max) [Hz]; a bandwidth beyond it decides only a target inside it.
    """
    f_min, f_max = f_range
    s = study_actuator.suffix(amplitude)
    hz, status = table[f"guaranteed_Hz_{method}_{s}"], table[f"guaranteed_status_{method}_{s}"]
    out = []
    for f, st in zip(hz, status):
        if st == "found":
            out.append(bool(f >= target_hz))
        elif st == "above_range" and target_hz <= f_max:
            out.append(True)
        elif st == "below_range" and target_hz >= f_min:
            out.append(False)
        else:
            out.append(None)
    return out


def _share(flags):
    return f"{100 * np.mean(flags):.1f} %" if len(flags) else "-"


def _judged(v):
    decided = [x for x in v if x is not None]
    k, n = sum(decided), len(decided)
    lo, hi = wilson(k, n)
    return k, n, lo, hi


def _nominal_params(study):
    """The nominal actuator's params (actuator 0: the base file with [set]), as the loader reads them."""
    return parse(study.params_text(0), source=study.source)


def _sweep_range(base):
    return base.experiment.sweep_freq_min_Hz, base.experiment.sweep_freq_max_Hz


def _headline_amplitude(study, amps):
    return study.target[0] if study.target else max(amps)


def _sensitivity(table, study, a):
    """[(key, rho, p, n)] of each varied key against the harmonic balance's guaranteed bandwidth at ``a``."""
    s = study_actuator.suffix(a)
    ok = (table["status"] == "ok") & (table[f"guaranteed_status_{HB}_{s}"] == "found")
    draws = ok & (table["actuator"] > 0)
    y = table.loc[draws, f"guaranteed_Hz_{HB}_{s}"].to_numpy(float)
    out = []
    for key in study.keys:
        x = table.loc[draws, key].to_numpy(float)
        if y.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
            out.append((key, math.nan, math.nan, int(y.size)))
            continue
        rho, p = spearmanr(x, y)
        out.append((key, float(rho), float(p), int(y.size)))
    return out


def pareto(x, y):
    """Indices of the points not dominated by another (lower x and higher y both better), by increasing x."""
    order = np.lexsort((-y, x))
    front, best = [], -np.inf
    for i in order:
        if y[i] > best:
            front.append(int(i))
            best = y[i]
    return front


def df_optimum(study):
    """(design, its row on the harmonic balance, note) of the inverse design's DF-only optimum over the study's ranges.

    None in the first two places, with the reason in the note, where the
    study sets no target or no deflection limit, or the search finds no design.
    """
    if study.kind == "tolerance":
        return None, None, "a tolerance study has no design space"
    if study.target is None or study.max_deflection_rad is None:
        return None, None, "the study sets no target (study.target_*) or no deflection limit (study.max_deflection_rad)"
    base = _nominal_params(study)
    amps = base.experiment.torque_amplitudes_Nm
    scale = {"n": 1.0, "k_s": N_PER_MM, "R": MM, "r": MM}
    ranges = {}
    for name, short in NSEE_KEYS.items():
        table, key = name.split(".")
        if name in study.keys and study.ranges[study.keys.index(name)] is not None:
            lo, hi = study.ranges[study.keys.index(name)]
        else:
            lo = hi = float(study.base[table][key])
        ranges[short] = (lo * scale[short], hi * scale[short]) if short != "n" else (int(lo), int(hi))
    req = inverse_design.Requirements(
        tau_min=min(amps),
        tau_max=max(amps),
        targets=(tuple(study.target),),
        theta_max=study.max_deflection_rad,
        motor=base.motor,
        **ranges,
    )
    designs = inverse_design.search(req, base.actuator.J_act, base.actuator.D_act)
    if not designs:
        return None, None, "the inverse design finds no design within the study's ranges"
    best = designs[0]
    text = inverse_design.params_text(study.params_text(0), best)
    try:
        params = parse(text, source="the DF-only optimum")
    except ParamsError as err:
        return best, None, f"its params file is refused: {err}"
    with tempfile.TemporaryDirectory(prefix="nsea-study-") as folder:
        return best, study_actuator.headline(params, folder), ""


def markdown(study, table, optimum):
    base = _nominal_params(study)
    amps, f_range = base.experiment.torque_amplitudes_Nm, _sweep_range(base)
    draws = table[table["actuator"] > 0]
    counts = draws["status"].value_counts()
    ok = draws[draws["status"] == "ok"]
    a = _headline_amplitude(study, amps)
    s = study_actuator.suffix(a)
    L = [f"# Study: `{study.source}`", ""]
    status_words = ", ".join(f"{counts.get(k, 0)} {k}" for k in study_actuator.STATUSES)
    abstract = [f"{len(draws)} actuators drawn ({study.kind}) about the base design (actuator 0): {status_words}."]
    if study.target:
        hb = verdicts(ok, HB, a, study.target[1], f_range)
        k, n, lo, hi = _judged(hb)
        df = verdicts(ok, DF, a, study.target[1], f_range)
        kd, nd, _, _ = _judged(df)
        agree = [x == y for x, y in zip(hb, df) if x is not None and y is not None]
        if n:
            abstract.append(
                f"On the harmonic balance of the exact model, the probability that the guaranteed 0 dB bandwidth at +-{a:g} N m "
                f"is at least {study.target[1]:g} Hz is {k / n:.3f} (95 % interval {lo:.3f}-{hi:.3f}, {k} of the {n} draws it decides); "
                f"{_undecided(ok, hb, s, k, len(draws))}. "
                f"The exact law's DF balance says {kd} of {nd}, and agrees with it on {_share(agree)} of the draws both decide."
            )
        else:
            abstract.append(
                f"No computed draw decides whether the guaranteed 0 dB bandwidth at +-{a:g} N m is at least {study.target[1]:g} Hz"
                + (f" ({_undecided(ok, hb, s, k, len(draws))})." if len(ok) else ": none was computed.")
            )
    g = ok.loc[ok[f"guaranteed_status_{HB}_{s}"] == "found", f"guaranteed_Hz_{HB}_{s}"].to_numpy(float)
    if g.size:
        abstract.append(
            f"95 % of the draws where it is found keep a guaranteed bandwidth of at least {np.percentile(g, 5, method='lower'):.2f} Hz at +-{a:g} N m "
            f"(median {np.median(g):.2f} Hz, nominal {_nominal(table, s)})."
        )
    if len(ok):
        hyst = (ok[f"jump_up_status_{HB}_{s}"] == "found") & (ok[f"jump_down_status_{HB}_{s}"] == "found")
        lowered = ok[f"every_family_status_{s}"] == "lowered"
        abstract.append(
            f"At +-{a:g} N m the response is hysteretic (both folds of the main resonance in the sweep range) in "
            f"{_share(hyst)} of the computed draws; an asymmetric or subharmonic family lowers the guaranteed bandwidth in {_share(lowered)}."
        )
        sens = [x for x in _sensitivity(table, study, a) if np.isfinite(x[1])]
        if sens:
            key, rho, p, n = max(sens, key=lambda x: abs(x[1]))
            abstract.append(
                f"The spread of that bandwidth follows `{key}` most (Spearman rho {rho:+.2f} over {n} draws)."
                if abs(rho) >= RHO_NOTABLE and p < P_NOTABLE
                else f"No varied key stands out in the spread of that bandwidth (largest |rho| {abs(rho):.2f}, `{key}`, p = {p:.2g}, over {n} draws)."
            )
        abstract.append(_drive_sentence(base, ok, s, a))
    L += abstract + [""]
    L += _amplitude_table(study, ok, amps, f_range)
    L += _sensitivity_section(study, table, a)
    if study.kind != "tolerance":
        L += _pareto_section(study, table, optimum, a, f_range)
    L += _varied_section(study)
    L += _status_section(draws)
    return "\n".join(L) + "\n"


def _undecided(ok, verdict, s, met, drawn):
    """The draws the target leaves undecided, in words: how many, why (their status), and the bound they set.

    ``drawn``: every draw, computed or not; the bound counts the undecided and the uncomputed ones as misses.
    """
    statuses = ok[f"guaranteed_status_{HB}_{s}"].astype(str).to_numpy()
    why = sorted({st for st, v in zip(statuses, verdict) if v is None})
    undecided = np.array([v is None for v in verdict], dtype=bool)
    apart = drawn - len(verdict)  # rejected, over the time limit or failed
    words = []
    if why:
        counts = "; ".join(f"{int(np.sum(statuses[undecided] == st))} {st}: {BANDWIDTH_STATUSES[st]}" for st in why)
        words.append(f"{int(undecided.sum())} computed draws undecided ({counts})")
    if apart:
        words.append(f"{apart} not computed")
    if not words:
        return "every draw decided"
    return "; ".join(words) + f"; counted as misses, {met} of all {drawn} meet it ({met / drawn:.3f})"


def _nominal(table, s):
    row = table[table["actuator"] == 0].iloc[0]
    if row["status"] != "ok":
        return f"not computed ({row['status']})"
    status = row[f"guaranteed_status_{HB}_{s}"]
    return f"{row[f'guaranteed_Hz_{HB}_{s}']:.2f} Hz" if status == "found" else f"none ({status})"


def _drive_sentence(base, ok, s, a):
    drive = ok[f"drive_{s}"].astype(str)
    speed = ok[f"peak_speed_rad_s_{s}"].to_numpy(float)
    torque = ok[f"peak_torque_Nm_{s}"].to_numpy(float)
    if not np.isfinite(speed).any():
        return f"No draw has a guaranteed bandwidth at +-{a:g} N m to hold, so none says what the drive must deliver there."
    top = f"up to {np.nanmax(torque):.3g} N m and {np.nanmax(speed):.3g} rad/s"
    if base.motor is None:
        return f"Open loop at that bandwidth the drive must deliver {top} (no [motor] table: no limit applied)."
    judged = drive != "unknown"  # a draw without a bandwidth to hold is not judged
    within = int(np.sum(drive[judged] == "within"))
    return (
        f"Open loop at that bandwidth the drive must deliver {top}; the [motor] table's drive has it in {within} of the "
        f"{int(judged.sum())} draws with a guaranteed bandwidth there ({_share(drive[judged] == 'within')})."
    )


def _amplitude_table(study, ok, amps, f_range):
    L = [
        "## Per torque amplitude",
        "",
        "Harmonic balance of the exact model (`multiharmonic`) and the exact law's DF balance (`df_exact`), over the computed draws: the guaranteed bandwidth's median and 5-95 % range where found, the share hysteretic, the share an orbit family lowers, and the largest drive speed needed at the guaranteed bandwidth.",
        "",
        "| A_tau [N m] | found | guaranteed, median [Hz] | 5-95 % [Hz] | DF balance, median [Hz] | P(meets target) | hysteretic | lowered | peak speed needed [rad/s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for a in amps:
        s = study_actuator.suffix(a)
        found = ok[ok[f"guaranteed_status_{HB}_{s}"] == "found"]
        g = found[f"guaranteed_Hz_{HB}_{s}"].to_numpy(float)
        dfv = ok.loc[ok[f"guaranteed_status_{DF}_{s}"] == "found", f"guaranteed_Hz_{DF}_{s}"].to_numpy(float)
        med = f"{np.median(g):.2f}" if g.size else "-"
        span = f"{np.percentile(g, 5):.2f}-{np.percentile(g, 95):.2f}" if g.size else "-"
        dmed = f"{np.median(dfv):.2f}" if dfv.size else "-"
        if study.target:
            k, n, lo, hi = _judged(verdicts(ok, HB, a, study.target[1], f_range))
            p = f"{k / n:.3f} ({lo:.3f}-{hi:.3f})" if n else "-"
        else:
            p = "no target"
        hyst = (ok[f"jump_up_status_{HB}_{s}"] == "found") & (ok[f"jump_down_status_{HB}_{s}"] == "found")
        lowered = ok[f"every_family_status_{s}"] == "lowered"
        speed = ok[f"peak_speed_rad_s_{s}"].to_numpy(float)
        top = f"{np.nanmax(speed):.3g}" if np.isfinite(speed).any() else "-"
        L.append(
            f"| {a:g} | {len(found)} of {len(ok)} | {med} | {span} | {dmed} | {p} | {_share(hyst)} | {_share(lowered)} | {top} |"
        )
    target = (
        f" The target: at least {study.target[1]:g} Hz at its amplitude, judged at every amplitude alike."
        if study.target
        else ""
    )
    return L + ["", f"P(meets target): decided draws only, with the 95 % Wilson interval.{target}", ""]


def _sensitivity_section(study, table, a):
    L = [
        f"## What drives the spread at +-{a:g} N m",
        "",
        "Spearman rank correlation of each varied key with the harmonic balance's guaranteed bandwidth (draws where it is found); figure `study_sensitivity.pdf`.",
        "",
        "| key | rho | p-value | draws |",
        "|---|---|---|---|",
    ]
    for key, rho, p, n in _sensitivity(table, study, a):
        p_text = f"{p:.2g}" if p >= 1e-16 else "< 1e-16"
        L.append(f"| `{key}` | {rho:+.3f} | {p_text} | {n} |" if np.isfinite(rho) else f"| `{key}` | - | - | {n} |")
    return L + [""]


def _front(table, a):
    s = study_actuator.suffix(a)
    ok = table[(table["status"] == "ok") & (table[f"guaranteed_status_{HB}_{s}"] == "found")]
    x = ok["df_stiffness_Nm_per_rad"].to_numpy(float)
    y = ok[f"guaranteed_Hz_{HB}_{s}"].to_numpy(float)
    return ok, x, y, pareto(x, y)


def _pareto_section(study, table, optimum, a, f_range):
    ok, x, y, front = _front(table, a)
    L = [
        f"## Pareto front: compliance against guaranteed bandwidth at +-{a:g} N m",
        "",
        "Compliance is the DF stiffness of the exact law at the smallest amplitude (lower: more compliant, the inverse design's objective); the bandwidth is the harmonic balance's. The designs no other beats on both, most compliant first (figure `study_pareto.pdf`):",
        "",
        "| actuator | " + " | ".join(f"`{k}`" for k in study.keys) + " | DF stiffness [N m/rad] | guaranteed [Hz] |",
        "|---|" + "---|" * (len(study.keys) + 2),
    ]
    for i in front:
        row = ok.iloc[i]
        L.append(
            f"| {int(row['actuator'])} | "
            + " | ".join(f"{row[k]:.4g}" for k in study.keys)
            + f" | {x[i]:.4g} | {y[i]:.2f} |"
        )
    L.append("")
    if study.target:
        L += _most_compliant(study, ok, x, y, a)
    design, row, note = optimum
    if design is None:
        L.append(f"The inverse design's DF-only optimum is not marked: {note}.")
    else:
        words = f"n = {design.n_springs}, k_s = {design.k_s / N_PER_MM:.4g} N/mm, R = {design.R / MM:.4g} mm, r = {design.r / MM:.4g} mm"
        if row is None:
            L.append(f"The inverse design's DF-only optimum ({words}) could not be checked: {note}.")
        else:
            s = study_actuator.suffix(a)
            g, gs = row[f"guaranteed_Hz_{HB}_{s}"], row[f"guaranteed_status_{HB}_{s}"]
            value = f"{g:.2f} Hz" if gs == "found" else f"none in the sweep range ({gs}: {BANDWIDTH_STATUSES[gs]})"
            judged = ""
            if study.target:
                (verdict,) = verdicts(pd.DataFrame({k: [v] for k, v in row.items()}), HB, a, study.target[1], f_range)
                judged = {True: ": it meets", False: ": it does not meet", None: ": undecided on"}[verdict]
                judged += " the target on the exact model"
            L.append(
                f"The inverse design's DF-only optimum ({words}; DF stiffness {row['df_stiffness_Nm_per_rad']:.4g} N m/rad) "
                f"has on the harmonic balance a guaranteed bandwidth of {value}{judged}."
            )
    return L + [""]


def _most_compliant(study, ok, x, y, a):
    """The most compliant computed design meeting the target; like for like with the inverse design, within its deflection limit too."""
    target, limit = study.target[1], study.max_deflection_rad
    theta = ok["static_deflection_rad"].to_numpy(float)
    cases = [(y >= target, "")]
    if limit is not None:
        words = f" with a static deflection of at most {limit:g} rad at +-{a:g} N m (the inverse design's limit)"
        cases.append(((y >= target) & (theta <= limit), words))
    L = []
    for meets, words in cases:
        if meets.any():
            i = int(np.argmin(np.where(meets, x, np.inf)))
            L.append(
                f"The most compliant computed design meeting {target:g} Hz on the harmonic balance{words}: actuator {int(ok.iloc[i]['actuator'])}, "
                f"DF stiffness {x[i]:.4g} N m/rad, {y[i]:.2f} Hz, static deflection {theta[i]:.3f} rad."
            )
        else:
            L.append(f"No computed design meets {target:g} Hz at +-{a:g} N m on the harmonic balance{words}.")
    return L


def _varied_section(study):
    L = ["## What was varied", "", "| key | drawn as |", "|---|---|"]
    L += [f"| `{k}` | {law} |" for k, law in zip(study.keys, study.laws)]
    return L + [
        "",
        f"Per actuator time limit: {study.time_limit_s:g} s. Table: `study.csv` (one row per actuator, actuator 0 the base design); columns named `<quantity>_<balance>_<amplitude>Nm`, as in results/bandwidth.csv, folds.csv, fold_curves.csv and datasheet.csv.",
        "",
    ]


def _status_section(draws):
    L = ["## Statuses", "", "| status | draws | meaning |", "|---|---|---|"]
    counts = draws["status"].value_counts()
    L += [f"| `{k}` | {counts.get(k, 0)} | {v} |" for k, v in study_actuator.STATUSES.items()]
    errors = draws.loc[draws["status"] != "ok", ["actuator", "status", "error"]].head(5)
    if len(errors):
        L += ["", "The first not computed:", ""]
        L += [f"- actuator {int(r.actuator)} ({r.status}): {r.error}" for r in errors.itertuples()]
    return L + [""]


def figures(study, table, optimum):
    """{stem: matplotlib figure} of the study."""
    from pipeline.figures import style  # matplotlib, only where a figure is drawn

    amps = _nominal_params(study).experiment.torque_amplitudes_Nm
    a = _headline_amplitude(study, amps)
    s = study_actuator.suffix(a)
    ok = table[(table["status"] == "ok") & (table["actuator"] > 0)]
    out = {}

    fig = style.figure(2.3)
    ax = fig.subplots()
    for method, colour, name in ((HB, BLUE, "harmonic balance"), (DF, ORANGE, "exact law's DF")):
        v = ok.loc[ok[f"guaranteed_status_{method}_{s}"] == "found", f"guaranteed_Hz_{method}_{s}"].to_numpy(float)
        if v.size:
            ax.ecdf(v, color=colour, label=name, linestyle="-" if method == HB else "--")
    if study.target:
        ax.axvline(study.target[1], color=VERMILLION, linestyle=":", label=f"target {study.target[1]:g} Hz")
    ax.set_xlabel(f"guaranteed 0 dB bandwidth at ±{a:g} N m [Hz]")
    ax.set_ylabel("share of draws at or below")
    ax.set_ylim(0, 1)
    if ax.lines:
        ax.legend(loc="best")
    else:
        ax.text(0.5, 0.5, "no draw has a guaranteed bandwidth", ha="center", va="center", transform=ax.transAxes)
    out["study_bandwidth"] = fig

    sens = _sensitivity(table, study, a)
    fig = style.figure(1.1 + 0.25 * len(sens))
    ax = fig.subplots()
    rho = [0.0 if not np.isfinite(r) else r for _, r, _, _ in sens]
    ax.barh(range(len(sens)), rho, color=BLUE)
    names = [k.split(".", 1)[1] for k, *_ in sens]
    ax.set_yticks(range(len(sens)), names if len(set(names)) == len(names) else [k for k, *_ in sens])
    ax.invert_yaxis()
    ax.set_xlim(-1, 1)
    ax.axvline(0, color="0.3", linewidth=0.6)
    ax.set_xlabel("rank correlation with bandwidth")
    out["study_sensitivity"] = fig

    if study.kind != "tolerance":
        pts, x, y, front = _front(table, a)
        fig = style.figure(2.9)
        ax = fig.subplots()
        limit = study.max_deflection_rad
        within = pts["static_deflection_rad"].to_numpy(float) <= limit if limit is not None else np.ones(len(x), bool)
        ax.scatter(x[within], y[within], s=6, color=SKY, label="computed designs", linewidths=0)
        if limit is not None:
            # the inverse design's limit: the designs it could not choose, drawn apart
            ax.scatter(
                x[~within],
                y[~within],
                s=6,
                facecolors="none",
                edgecolors="0.45",
                linewidths=0.5,
                label=f"deflection > {limit:g} rad",
            )
        ax.plot(x[front], y[front], color=BLUE, marker="o", markersize=3, label="Pareto front")
        design, row, _ = optimum
        if row is not None and row[f"guaranteed_status_{HB}_{s}"] == "found":
            ax.plot(
                [row["df_stiffness_Nm_per_rad"]],
                [row[f"guaranteed_Hz_{HB}_{s}"]],
                marker="*",
                markersize=9,
                color=VERMILLION,
                linestyle="none",
                label="DF-only optimum",
            )
        if study.target:
            ax.axhline(study.target[1], color="0.3", linestyle=":", linewidth=0.8, label="target")
        ax.set_xlabel(f"DF stiffness at {min(amps):g} N m [N m/rad]")
        ax.set_ylabel(f"guaranteed bandwidth at ±{a:g} N m [Hz]")
        ax.legend(loc="lower right")
        out["study_pareto"] = fig
    return out


def write(study, out, table_path):
    """Write study.md and the figures into ``out`` from the table at ``table_path``."""
    from pipeline.figures import style

    table = pd.read_csv(table_path, keep_default_na=False, na_values=["nan", ""])
    optimum = df_optimum(study)
    stage.write_atomic(Path(out) / "study.md", markdown(study, table, optimum))
    for stem, fig in figures(study, table, optimum).items():
        style.save(fig, out, stem)
