"""Stage: Table II (zero-crossing frequencies) and the study of what it means.

The paper's Table II gives, per torque amplitude, the frequency at which
the gain crosses 0 dB for the physical model and the DF model. Its stated
method is eq. (gain), the RMS ratio over [T, 2T] from rest, with the DF of
eq. (df) at the A of eq. (nr); it does not say which frequency grid or
crossing rule (pipeline.solvers.crossings). Table II here is that stated method,
the same for both models (HEADLINE: eq. gain, the coarsest sweep grid, the
first frequency below 0 dB after the gain's peak), for every actuator. The
crossing under every other combination is computed too
(table2_interpretations.csv), and the combinations closest to the paper
are reported as a sensitivity study, never as the reproduction. A crossing
the sweep range does not hold is NaN with a ``status`` saying why
(pipeline.solvers.crossings.CROSSING_STATUSES).

Reads ``fa_phs.csv``, ``fa_dfs.csv`` and data/paper.toml; writes
``table2.csv``, ``table2_interpretations.csv`` and ``table2.md``.
"""

import math

import numpy as np
import pandas as pd

from pipeline.build import markdown, stage
from pipeline.model.published import PAPER
from pipeline.model.result_names import GAIN_COLUMNS, PAPER_DF
from pipeline.solvers.crossings import (
    CLAIMED_AGREEMENT_HZ,
    CROSSING_STATUSES,
    RULES,
    STATED_RULE,
    agreement_verdict,
    deviations,
    mixed_definitions,
    stated_method,
    zero_crossing,
    zero_crossing_frequency,
)

WRITES = {
    "table2.csv": "Table II by the paper's stated method, the same for both models (eq. (21) over [T, 2T], the coarsest grid, the first frequency below 0 dB after the peak, the DF of eq. (20) at A from eq. (22)): per amplitude and model, the paper's and the reproduced 0 dB crossing, its `status` (`found`; `above_range`: still at or above 0 dB at the top of the sweep range; `below_throughout`: below 0 dB at every swept frequency) and the definition as columns (`stiffness`, `inversion`, `gain_definition`, `grid_step_Hz`, `crossing_rule`)",
    "table2_interpretations.csv": "the crossing and its `status` under every gain definition, grid, crossing rule and DF variant, with each variant's max and RMS deviation from the paper",
    "table2.md": "Table II by the stated method and its like-for-like verdict; the sensitivity to the definition (every combination, and the best fits to the paper, labelled as fits), and the physical effects (jump, transients, subharmonics) behind it",
}
READS = ("fa_phs.csv", "fa_dfs.csv")

# The paper's stated method, for both models (the grid: the coarsest of the params).
HEADLINE = dict(gain_definition="eq_gain_window", crossing_rule=STATED_RULE)


def _columns(table):
    return {k: np.array(v) for k, v in table.items()}


def interpretations(phs, dfs, amplitudes):
    """Every variant's crossing per amplitude.

    Both sweeps in one long table (a row per case and gain definition), and
    a group-by over what makes a variant (model, DF stiffness and
    inversion, grid, gain definition) and the amplitude: each group is one
    sweep, read under every crossing rule. A combination no sweep ran is an
    empty sweep (its status says so).

    Returns
    -------
    list of dict
        One per variant: model, stiffness, inversion, gain_definition,
        grid_step_Hz, crossing_rule, ``freqs`` and ``statuses`` (one per
        amplitude), in the order: physical, then the DF variants sorted;
        grids coarsest first; GAIN_COLUMNS' order; RULES' order.
    """
    numeric = ["freq_Hz", "grid_step_Hz", "amplitude_Nm", *GAIN_COLUMNS.values()]
    frames = [
        pd.DataFrame({k: phs[k] for k in numeric}).assign(model="physical", stiffness="exact_law", inversion="none"),
        pd.DataFrame({k: dfs[k] for k in (*numeric, "stiffness", "inversion")}).assign(model="describing_function"),
    ]
    cases = pd.concat([f.astype({k: float for k in numeric}) for f in frames], ignore_index=True)
    long = cases.melt(
        id_vars=["model", "stiffness", "inversion", "grid_step_Hz", "amplitude_Nm", "freq_Hz"],
        value_vars=list(GAIN_COLUMNS.values()),
        var_name="column",
        value_name="gain_dB",
    )
    keys = ["model", "stiffness", "inversion", "grid_step_Hz", "column", "amplitude_Nm"]
    sweeps = {key: (g["freq_Hz"].to_numpy(), g["gain_dB"].to_numpy()) for key, g in long.groupby(keys, sort=False)}
    empty = (np.zeros(0), np.zeros(0))

    sources = [("physical", "exact_law", "none")]
    sources += [("describing_function", s, i) for s, i in sorted(set(zip(dfs["stiffness"], dfs["inversion"])))]
    out = []
    for model, stiffness, inversion in sources:
        grids = sorted(set(cases["grid_step_Hz"][cases["model"] == model]), reverse=True)
        for grid in grids:
            for gain_name, column in GAIN_COLUMNS.items():
                runs = []
                for a in amplitudes:
                    f, g = sweeps.get((model, stiffness, inversion, grid, column, a), empty)
                    order = np.argsort(f)
                    runs.append((f[order], g[order]))
                for rule in RULES:
                    found = [zero_crossing(f, g, rule) for f, g in runs]
                    out.append(
                        dict(
                            model=model,
                            stiffness=stiffness,
                            inversion=inversion,
                            gain_definition=gain_name,
                            grid_step_Hz=grid,
                            crossing_rule=rule,
                            freqs=np.array([x for x, _ in found]),
                            statuses=np.array([st for _, st in found]),
                        )
                    )
    return out


def _preference(v):
    # Among equally close variants prefer the paper's own choices.
    paper_df = (v["stiffness"], v["inversion"]) == PAPER_DF or v["model"] == "physical"
    return (
        not paper_df,
        v["gain_definition"] != "eq_gain_window",
        v["grid_step_Hz"] != 1.0,
        RULES.index(v["crossing_rule"]),
    )


def best_variant(variants, model, paper):
    """The variant of ``model`` closest to the paper: least RMS, then max, deviation."""
    candidates = [v for v in variants if v["model"] == model]
    return min(candidates, key=lambda v: (*deviations(v["freqs"], paper), _preference(v)))


def headline_variant(variants, model):
    """The variant of ``model`` under the paper's stated method (HEADLINE, coarsest grid, paper's DF)."""
    coarsest = max(v["grid_step_Hz"] for v in variants)
    return next(
        v
        for v in variants
        if v["model"] == model
        and v["grid_step_Hz"] == coarsest
        and all(v[k] == x for k, x in HEADLINE.items())
        and (model == "physical" or (v["stiffness"], v["inversion"]) == PAPER_DF)
    )


def describe(v):
    """The variant as the ``definition`` string of table2.csv."""
    parts = [f"gain={v['gain_definition']}", f"grid={v['grid_step_Hz']:g}Hz", f"rule={v['crossing_rule']}"]
    if v["model"] == "describing_function":
        parts[1:1] = [f"stiffness={v['stiffness']}", f"inversion={v['inversion']}"]
    else:
        parts.insert(1, "stiffness=exact_law")
    return "; ".join(parts)


def build(params, results):
    phs = _columns(stage.read_csv(results / "fa_phs.csv"))
    dfs = _columns(stage.read_csv(results / "fa_dfs.csv"))
    paper = PAPER["table2"]
    amps = np.array(params.experiment.torque_amplitudes_Nm)
    variants = interpretations(phs, dfs, amps)
    paper_of = {"physical": paper["physical_Hz"], "describing_function": paper["describing_function_Hz"]}
    paper_amps = np.array(paper["amplitude_Nm"], dtype=float)
    # The paper's column applies where its amplitudes are the params' ones.
    same_amps = paper_amps.size == amps.size and np.allclose(paper_amps, amps)
    cmp = {m: np.array(p, dtype=float) if same_amps else np.full(amps.size, np.nan) for m, p in paper_of.items()}

    inter = {
        k: []
        for k in (
            "model",
            "stiffness",
            "inversion",
            "gain_definition",
            "grid_step_Hz",
            "crossing_rule",
            "amplitude_Nm",
            "paper_Hz",
            "reproduced_Hz",
            "status",
            "difference_Hz",
            "variant_max_abs_dev_Hz",
            "variant_rms_dev_Hz",
        )
    }
    for v in variants:
        worst, rms = deviations(v["freqs"], cmp[v["model"]])
        for i, a in enumerate(amps):
            for key in ("model", "stiffness", "inversion", "gain_definition", "crossing_rule"):
                inter[key].append(v[key])
            inter["grid_step_Hz"].append(v["grid_step_Hz"])
            inter["amplitude_Nm"].append(a)
            inter["paper_Hz"].append(cmp[v["model"]][i])
            inter["reproduced_Hz"].append(v["freqs"][i])
            inter["status"].append(v["statuses"][i])
            inter["difference_Hz"].append(v["freqs"][i] - cmp[v["model"]][i])
            inter["variant_max_abs_dev_Hz"].append(worst)
            inter["variant_rms_dev_Hz"].append(rms)

    table = {
        k: []
        for k in (
            "amplitude_Nm",
            "model",
            "paper_Hz",
            "reproduced_Hz",
            "status",
            "difference_Hz",
            "stiffness",
            "inversion",
            "gain_definition",
            "grid_step_Hz",
            "crossing_rule",
        )
    }
    chosen = {}
    for model in ("physical", "describing_function"):
        v = headline_variant(variants, model)
        chosen[model] = v
        for i, a in enumerate(amps):
            table["amplitude_Nm"].append(a)
            table["model"].append(model)
            table["paper_Hz"].append(cmp[model][i])
            table["reproduced_Hz"].append(v["freqs"][i])
            table["status"].append(v["statuses"][i])
            table["difference_Hz"].append(v["freqs"][i] - cmp[model][i])
            for key in ("stiffness", "inversion", "gain_definition", "grid_step_Hz", "crossing_rule"):
                table[key].append(v[key])
    order = np.lexsort((np.array(table["model"]) != "physical", np.array(table["amplitude_Nm"])))
    table = {k: np.array(col)[order] for k, col in table.items()}
    inter = {k: np.array(v) for k, v in inter.items()}
    md = report(params, phs, variants, chosen, cmp, amps, same_amps, mixed_definitions(inter, amps))
    return {
        "table2.csv": stage.csv_text(table),
        "table2_interpretations.csv": stage.csv_text(inter),
        "table2.md": md,
    }


def _digits(v):
    """Decimals a variant's crossings carry: none on a whole-hertz grid read at grid frequencies, else one."""
    on_grid = v["crossing_rule"] != "interpolated" and float(v["grid_step_Hz"]).is_integer()
    return 0 if on_grid else 1


def _fmt(x, digits=1):
    return "n/a" if not np.isfinite(x) else f"{x:.{digits}f}"


def _row(values, digits=1):
    return " | ".join(_fmt(x, digits) for x in values)


def _list(values, digits=1):
    return ", ".join(_fmt(x, digits) for x in values)


def like_for_like(variants, amps):
    """max |physical - DF| [Hz] under each shared (gain, grid, rule), per DF variant.

    Returns
    -------
    list of dict
        gain_definition, grid_step_Hz, crossing_rule, stiffness, inversion,
        gap (max over the amplitudes where both cross inside the range; NaN
        if none), amplitude (where the gap is largest), found (amplitudes
        with both crossings).
    """
    out = []
    key = ("gain_definition", "grid_step_Hz", "crossing_rule")
    physical = {tuple(v[k] for k in key): v for v in variants if v["model"] == "physical"}
    for v in variants:
        if v["model"] != "describing_function":
            continue
        p = physical[tuple(v[k] for k in key)]
        d = np.abs(np.asarray(v["freqs"]) - np.asarray(p["freqs"]))
        ok = np.isfinite(d)
        out.append(
            {
                **{k: v[k] for k in key},
                "stiffness": v["stiffness"],
                "inversion": v["inversion"],
                "gap": float(d[ok].max()) if ok.any() else math.nan,
                "amplitude": float(np.asarray(amps)[ok][np.argmax(d[ok])]) if ok.any() else math.nan,
                "found": int(ok.sum()),
            }
        )
    return out


def report(params, phs, variants, chosen, cmp, amps, same_amps, mixed):
    """table2.md: Table II by the paper's stated method, its verdict, and the sensitivity to the definition."""
    amp_head = " | ".join(f"+-{a:g}" for a in amps)
    verdict, sentence = agreement_verdict(
        chosen["physical"]["freqs"],
        chosen["describing_function"]["freqs"],
        amps,
        stated_method(chosen["physical"]["grid_step_Hz"]),
    )
    lines = [
        "# Table II: zero-crossing frequencies, and what they mean",
        "",
        f"Written by `make` from `fa_phs.csv` and `fa_dfs.csv` (params: `{params.source}`); every number below "
        "is computed from those files. Table II of the paper gives one 0 dB crossing per amplitude and model; "
        "the paper states eq. (gain) and the DF of eq. (df) at A from eq. (nr), not the frequency grid or the crossing rule. "
        f"The reproduction uses that stated method, the same for both models; {len(variants)} combinations of gain definition, "
        "grid, rule and DF variant were computed for the sensitivity study below (`table2_interpretations.csv`).",
        "",
        *_abstract(chosen, cmp, amps, same_amps, verdict, mixed),
        "## Table II",
        "",
        f"| model | {amp_head} |",
        "|---|" + "---|" * len(amps),
    ]
    for model, label in (("physical", "physical model"), ("describing_function", "describing function")):
        lines.append(f"| {label}, paper | {_row(cmp[model], 0)} |")
        lines.append(f"| {label}, reproduced | {_row(chosen[model]['freqs'], _digits(chosen[model]))} |")
    lines += ["", f"**Verdict ({verdict}).** {sentence}", ""] + ([mixed, ""] if mixed else [])
    if same_amps:
        for model in ("physical", "describing_function"):
            worst, rms = deviations(chosen[model]["freqs"], cmp[model])
            lines.append(
                f"- {model}: the reproduction by the stated method is {_fmt(worst, 2)} Hz from the paper's row at worst (RMS {_fmt(rms, 2)} Hz)."
            )
    else:
        lines.append("- The params amplitudes differ from the paper's, so the paper's rows do not apply (n/a).")
    lines += _outside(params, chosen, amps)
    lines += _sensitivity(variants, cmp, amps, same_amps)
    lines += _definition_tables(variants, cmp)
    lines += ["", "## What explains the differences", ""] + _physics(phs, amps)
    return "\n".join(lines) + "\n"


def _abstract(chosen, cmp, amps, same_amps, verdict, mixed):
    """Three to five lines in plain words: both rows under one definition, the gap between them, how far from the paper."""
    phys, df = chosen["physical"]["freqs"], chosen["describing_function"]["freqs"]
    gap = np.abs(phys - df)
    grid = chosen["physical"]["grid_step_Hz"]
    d = max(_digits(chosen["physical"]), _digits(chosen["describing_function"]))
    span = f"+-{amps[0]:g} N m" if len(amps) == 1 else f"+-{amps[0]:g} ... +-{amps[-1]:g} N m"

    def crosses(model):
        v = chosen[model]
        if np.isfinite(v["freqs"]).any():
            return f"crosses 0 dB at {_list(v['freqs'], d)} Hz"
        why = sorted({CROSSING_STATUSES[st].split(":")[0] for st in v["statuses"]})
        return f"has no 0 dB crossing in the sweep range ({'; '.join(why)})"

    L = [
        f"**In short.** Read the same way for both models (eq. gain over [T, 2T] from rest, the {grid:g} Hz grid, the first frequency below 0 dB after the peak: "
        f"the grid and rule are this reproduction's choice), at {span} the physical model {crosses('physical')} and the paper's DF model "
        f"{crosses('describing_function')}."
    ]
    if np.isfinite(gap).any():
        L.append(
            f"They differ by up to {np.nanmax(gap):.{d}f} Hz, within +-{CLAIMED_AGREEMENT_HZ:g} Hz at {int(np.sum(gap <= CLAIMED_AGREEMENT_HZ))} of {int(np.isfinite(gap).sum())} amplitudes: the paper's agreement claim is {verdict}."
        )
    if same_amps:
        d_p, d_d = deviations(phys, cmp["physical"])[0], deviations(df, cmp["describing_function"])[0]
        L.append(f"Each row is at most {_fmt(d_p, d)} Hz (physical) and {_fmt(d_d, d)} Hz (DF) from the paper's.")
    if mixed:
        L.append(mixed)
    return [" ".join(L), ""]


def _sensitivity(variants, cmp, amps, same_amps):
    """Like for like over every definition, and the best fits to the paper (a fit, not a reproduction)."""
    lines = []
    pairs = like_for_like(variants, amps)
    paper_df = [x for x in pairs if (x["stiffness"], x["inversion"]) == PAPER_DF and np.isfinite(x["gap"])]
    best_df = [x for x in pairs if x["stiffness"] != "secant" and np.isfinite(x["gap"])]
    secant = [x for x in pairs if x["stiffness"] == "secant" and np.isfinite(x["gap"])]
    lines += ["", "## Sensitivity: other definitions, and fits to the paper", ""]
    if paper_df:
        best = min(best_df, key=lambda x: x["gap"])
        lines.append(
            f"Like for like, every gain definition, grid and rule applied to both models: the paper's DF misses the physical crossings by "
            f"{min(x['gap'] for x in paper_df):.1f}-{max(x['gap'] for x in paper_df):.1f} Hz at worst over the amplitudes; the best describing-function variant "
            f"(`{best['stiffness']}`, inversion `{best['inversion']}`, {best['gain_definition']}, {best['grid_step_Hz']:g} Hz grid, {best['crossing_rule']}) by {best['gap']:.1f} Hz"
            + (
                f"; the secant stiffness tau(A)/A, which is not a describing function, by {min(x['gap'] for x in secant):.1f} Hz at best."
                if secant
                else "."
            )
        )
    if same_amps:
        df_all = [v for v in variants if v["model"] == "describing_function"]
        close = sum(deviations(v["freqs"], cmp["describing_function"])[0] <= 1.0 for v in df_all)
        lines += [""]
        for model in ("physical", "describing_function"):
            v = best_variant(variants, model, cmp[model])
            worst, rms = deviations(v["freqs"], cmp[model])
            lines.append(
                f"- Best fit to the paper's {model} row, over {sum(x['model'] == model for x in variants)} combinations: `{describe(v)}`, {_list(v['freqs'])} Hz, max deviation {_fmt(worst, 2)} Hz (RMS {_fmt(rms, 2)}): a fit, not a reproduction."
            )
        lines += [
            "",
            _verdict(variants, cmp),
            "",
            f"{close} of the {len(df_all)} DF combinations stay within 1 Hz of every entry of the paper's DF row, which is printed to 1 Hz; the closest one is the best of many, not evidence of what the paper ran.",
        ]
    return lines


def _definition_tables(variants, cmp):
    """The deviation from the paper of each gain definition, rule and grid, and of each DF variant."""
    lines = [
        "",
        "## How much the definition matters",
        "",
        "Max / RMS deviation from the paper [Hz] of each gain definition and crossing rule, on each grid (DF model: the paper's stiffness, eq. (df), with A from eq. (nr)):",
        "",
        "| model | gain | grid [Hz] | rule | max | RMS | reproduced |",
        "|---|---|---|---|---|---|---|",
    ]
    for v in variants:
        if v["model"] == "describing_function" and (v["stiffness"], v["inversion"]) != PAPER_DF:
            continue
        worst, rms = deviations(v["freqs"], cmp[v["model"]])
        lines.append(
            f"| {v['model']} | {v['gain_definition']} | {v['grid_step_Hz']:g} | {v['crossing_rule']} | {_fmt(worst, 2)} | {_fmt(rms, 2)} | {_list(v['freqs'])} |"
        )
    coarsest = max(v["grid_step_Hz"] for v in variants)
    lines += [
        "",
        f"DF stiffness and inversion (eq. gain window, {coarsest:g} Hz grid, first frequency below 0 dB after the peak):",
        "",
        "| stiffness | inversion | max | RMS | reproduced |",
        "|---|---|---|---|---|",
    ]
    for v in variants:
        if (
            v["model"] == "describing_function"
            and v["gain_definition"] == "eq_gain_window"
            and v["grid_step_Hz"] == coarsest
            and v["crossing_rule"] == "first_below_after_peak"
        ):
            worst, rms = deviations(v["freqs"], cmp["describing_function"])
            lines.append(
                f"| {v['stiffness']} | {v['inversion']} | {_fmt(worst, 2)} | {_fmt(rms, 2)} | {_list(v['freqs'])} |"
            )
    return lines


def _outside(params, chosen, amps):
    """Lines saying, in words, which crossings the sweep range does not hold."""
    rows = [
        (model, a, status)
        for model in ("physical", "describing_function")
        for a, status in zip(amps, chosen[model]["statuses"])
    ]
    return markdown.crossings_outside(rows, params.experiment)


def _summary(variants, cmp, model, **match):
    """(max, RMS) deviation ranges over the variants of ``model`` matching ``match``."""
    devs = [
        deviations(v["freqs"], cmp[model])
        for v in variants
        if v["model"] == model and all(v[k] == x for k, x in match.items())
    ]
    finite = [d for d in devs if np.isfinite(d[0])]
    return (min(d[0] for d in finite), max(d[0] for d in finite)) if finite else (math.nan, math.nan)


def _verdict(variants, cmp):
    """The measured answer to "which definition did the paper use", in words."""
    lo_w, hi_w = _summary(variants, cmp, "physical", gain_definition="eq_gain_window")
    lo_s, hi_s = _summary(variants, cmp, "physical", gain_definition="steady_state")
    paper_df = [
        v for v in variants if v["model"] == "describing_function" and (v["stiffness"], v["inversion"]) == PAPER_DF
    ]
    lo_pw, hi_pw = _summary(paper_df, cmp, "describing_function", gain_definition="eq_gain_window")
    lo_ps, hi_ps = _summary(paper_df, cmp, "describing_function", gain_definition="steady_state")

    def closer(lo_a, lo_b, a, b):
        return a if lo_a < lo_b else b if lo_b < lo_a else "neither"

    def crossing(rows, gain):
        v = next(
            x
            for x in rows
            if x["gain_definition"] == gain
            and x["grid_step_Hz"] == max(y["grid_step_Hz"] for y in rows)
            and x["crossing_rule"] == "interpolated"
        )
        return v["freqs"]

    phys_better = closer(lo_w, lo_s, "the eq. (gain) window", "the steady state")
    df_better = closer(lo_pw, lo_ps, "the eq. (gain) window", "the steady state")
    window_above = bool(np.all(crossing(paper_df, "eq_gain_window") > crossing(paper_df, "steady_state")))
    return (
        f"For the physical model, eq. (gain) taken literally (the window [T, 2T] from rest) misses the paper's row by "
        f"{_fmt(lo_w, 1)}-{_fmt(hi_w, 1)} Hz at worst over the grids and rules, the steady-state gain by "
        f"{_fmt(lo_s, 1)}-{_fmt(hi_s, 1)} Hz: closer is {phys_better}. For the DF model with the paper's stiffness "
        f"(eq. df at A from eq. nr) the window misses by {_fmt(lo_pw, 1)}-{_fmt(hi_pw, 1)} Hz and the steady state "
        f"(the linear |G(i omega, A)| of eq. lpv) by {_fmt(lo_ps, 1)}-{_fmt(hi_ps, 1)} Hz: closer is {df_better}. "
        + (
            "For the DF model the window's crossing lies above the steady state's at every amplitude: the start-up transient inside [T, 2T] adds to the gain just past resonance."
            if window_above
            else "The DF model's window and steady-state crossings are not ordered the same way at every amplitude."
        )
    )


def _physics(phs, amps):
    """Measured effects in the physical model's sweep on the finest grid."""
    grid = min(set(phs["grid_step_Hz"].astype(float)))
    on = phs["grid_step_Hz"].astype(float) == grid
    lines = [
        f"On the {grid:g} Hz grid, physical model, per amplitude: the largest drop of the steady-state gain between "
        "neighbouring frequencies (the jump down of a hardening spring past its resonance), the largest gap between "
        "the eq. (gain) window [T, 2T] from rest and the steady state near the crossing (the transient still inside "
        "the window), and the steady states that are not at the input period.",
        "",
        "| amplitude [N m] | largest steady drop [dB] | at [Hz] | max window - steady within 3 Hz of the crossing [dB] | subharmonic cases | unsettled cases |",
        "|---|---|---|---|---|---|",
    ]
    jump_at_crossing = 0
    for a in amps:
        sel = on & (phs["amplitude_Nm"].astype(float) == a)
        order = np.argsort(phs["freq_Hz"][sel].astype(float))
        f = phs["freq_Hz"][sel].astype(float)[order]
        gs = phs["gain_steady_dB"][sel].astype(float)[order]
        gw = phs["gain_eq_dB"][sel].astype(float)[order]
        P = phs["steady_periods"][sel].astype(int)[order]
        settled = phs["settled"][sel][order] == "true"
        drops = np.diff(gs)
        j = int(np.argmin(drops))
        fc = zero_crossing_frequency(f, gs, "interpolated")
        near = np.abs(f - fc) <= 3 if np.isfinite(fc) else np.zeros(f.size, dtype=bool)
        gap = float(np.max(np.abs(gw - gs)[near])) if near.any() else math.nan
        lines.append(
            f"| {a:g} | {-drops[j]:.1f} | {f[j]:.1f}-{f[j + 1]:.1f} | {_fmt(gap, 2)} | {int(np.sum(P > 1))} | {int(np.sum(~settled))} |"
        )
        jump_at_crossing += bool(np.isfinite(fc) and f[j] <= fc <= f[j + 1])
    lines += [
        "",
        "A subharmonic case settles on a response repeating every 2-4 input periods; an unsettled one had not repeated by `settle_max_time_s` (it is stopped and flagged in `fa_phs.csv`).",
        "",
        f"At {jump_at_crossing} of {len(amps)} amplitudes the steady-state 0 dB crossing lies inside the largest "
        "drop between neighbouring frequencies"
        + (
            ": the physical gain does not roll off through 0 dB, it jumps from above to far below it, as the "
            "paper's remark that the gains 'immediately dropped below 0 dB after the natural frequencies' says. "
            "Where the crossing is a jump, its frequency depends on which steady state the response from rest "
            "reaches, and no finer grid can move it."
            if jump_at_crossing == len(amps)
            else "; elsewhere the gain passes 0 dB without a jump."
        ),
    ]
    return lines


if __name__ == "__main__":
    stage.main(build)
