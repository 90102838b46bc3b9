"""Stage: every claim of the paper's text, judged, and the numbers beyond it.

Each claim the paper makes about its figures and tables gets a verdict,
"reproduced", "partly", "not reproduced" or "not testable", from a test
stated with its threshold and applied to every panel the claim speaks of,
the measured evidence, and the condition the verdict depends on (which
gain definition, which stiffness, which frequency). Table II is judged
like for like: both models under one definition, the paper's stated
equations with the grid and crossing rule it does not give chosen by the
reproduction (results/table2.csv, pipeline.solvers.crossings.agreement_verdict),
and the two rows read with two definitions (pipeline.solvers.crossings.mixed_definitions). The beyond-the-
paper results get their headline numbers.

Reads results/ only (the sweeps, traces, Table II, the steady-state
results, the controller, the derivations' verdicts) and data/paper.toml;
writes ``claims.json``, which paper_figs/REPORT.md renders.
"""

import json

import numpy as np

from pipeline.build import stage
from pipeline.model.numbering import eq, fig_number
from pipeline.model.published import PAPER
from pipeline.model.result_names import GAIN_COLUMNS, PAPER_DF
from pipeline.solvers.crossings import (
    CLAIMED_AGREEMENT_HZ,
    CROSSING_STATUSES,
    agreement_verdict,
    mixed_definitions,
    stated_method,
    zero_crossing,
)

WRITES = {
    "claims.json": "every claim of the paper's text: verdict (reproduced, partly, not reproduced, not testable), evidence, condition and test; the like-for-like Table II sentence; the headline numbers of the beyond-the-paper results. `paper_figs/REPORT.md` renders it",
}
READS = (
    "operating_points.csv",
    "nseechara.csv",
    "phsresult.csv",
    "dfsresult.csv",
    "table2.csv",
    "table2_interpretations.csv",
    "fa_phs.csv",
    "fa_dfs.csv",
    "bandwidth.csv",
    "folds.csv",
    "dfaccuracy.csv",
    "controller.csv",
    "deliverable_torque.csv",
    "derivations.json",
)

VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")
CENTRE_TOLERANCE = 0.2  # "follows the centre": DF amplitude within 20 % of the physical first harmonic
SUDDEN_DROP_DB = 10.0  # "immediately dropped": more than this across the crossing in one grid step
NO_DROP_DB = 1.0  # "no sudden drop": less than this
CATCH_UP_TOLERANCE = 0.05  # "catches up at the peak": the output meets the input's peak to within this share
GAINS = {
    "eq_gain_window": (GAIN_COLUMNS["eq_gain_window"], "eq. (gain) over [T, 2T] from rest"),
    "steady_state": (GAIN_COLUMNS["steady_state"], "the steady state"),
}


def claim(label, quote, verdict, evidence, condition, test):
    """One judged claim: the paper's words, the verdict, what was measured, on what it depends, how it was judged."""
    if verdict not in VERDICTS:
        raise ValueError(f"unknown verdict {verdict!r}")
    return dict(label=label, claim=quote, verdict=verdict, evidence=evidence, condition=condition, test=test)


def _case(traces, amplitude, freq):
    sel = (traces["amplitude_Nm"] == amplitude) & np.isclose(traces["freq_Hz"], freq)
    return {k: v[sel] for k, v in traces.items()} if sel.any() else None


def _steady(c):
    """The settled part of a trace: its last P input periods (whole periods, period end excluded)."""
    P = max(int(c["steady_periods"][0]), 1)
    per_period = int(round(1.0 / (c["freq_Hz"][0] * (c["t_s"][-1] - c["t_s"][-2]))))  # the trace's samples per period
    n = P * per_period
    return {k: v[-n - 1 : -1] for k, v in c.items()}


def _harmonics(x):
    """Amplitudes of the DFT harmonics of a whole number of periods."""
    return 2 * np.abs(np.fft.rfft(x)) / x.size


def _sweep(table, a, column, model):
    """(f, gain) of one amplitude on the finest grid, the paper's DF for the DF model."""
    sel = (table["grid_step_Hz"] == table["grid_step_Hz"].min()) & (table["amplitude_Nm"] == a)
    if model == "describing_function":
        sel &= (table["stiffness"] == PAPER_DF[0]) & (table["inversion"] == PAPER_DF[1])
    order = np.argsort(table["freq_Hz"][sel])
    return table["freq_Hz"][sel][order], table[column][sel][order]


def _span_x(ratios):
    """Ratios in words: "0.97 x", or "0.95-1.02 x" where the input's peaks differ."""
    lo, hi = float(np.min(ratios)), float(np.max(ratios))
    return f"{lo:.2f} x" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}-{hi:.2f} x"


def _hz(x, digits=1):
    return f"{x:.{digits}f}" if np.isfinite(x) else "none"


def design_claim(op, paper, steady):
    c = paper["design_claim"]
    quote = f"It was designed to achieve a saturation frequency of more than {c['saturation_freq_more_than_Hz']:g} Hz at torque amplitude of +-{c['torque_amplitude_Nm']:g} Nm from {eq('wsat')} and {eq('kdes')}, {eq('tns')} and Table I."
    at = op["amplitude_Nm"] == c["torque_amplitude_Nm"]
    if not at.any():
        return claim(
            "tab:phypara",
            quote,
            "not testable",
            f"the params amplitudes do not include +-{c['torque_amplitude_Nm']:g} N m",
            "the claim is about Table I's actuator",
            "",
        )
    f = {k: float(op[f"{k}_sat_freq_Hz"][at][0]) for k in ("secant", "df_maclaurin", "tangent")}
    limit = c["saturation_freq_more_than_Hz"]
    g = steady.get(c["torque_amplitude_Nm"], (np.nan, ""))
    ok = {k: v > limit for k, v in f.items()}
    # judged by the equations the claim cites; the other stiffnesses are its condition
    others = ", ".join(
        f"{'holds' if ok[k] else 'fails'} with {words}"
        for k, words in (("df_maclaurin", "the paper's own DF N_tau(A)"), ("tangent", "the tangent stiffness"))
    )
    return claim(
        "tab:phypara",
        quote,
        "reproduced" if ok["secant"] else "not reproduced",
        f"eq. (wsat) with the secant stiffness tau_ns(theta)/theta of eqs. (kdes), (tns): {f['secant']:.2f} Hz; with the paper's DF N_tau(A), eq. (df): {f['df_maclaurin']:.2f} Hz; "
        f"with the tangent stiffness: {f['tangent']:.2f} Hz; the guaranteed steady-state 0 dB bandwidth there is {_hz(g[0], 2)} Hz (results/bandwidth.csv).",
        f"by the equations the claim cites (eqs. wsat, kdes, tns: the secant stiffness); it {others}",
        f"saturation frequency > {limit:g} Hz at +-{c['torque_amplitude_Nm']:g} N m by eqs. (wsat), (kdes), (tns)",
    )


def trace_claims(params, phys, dfs):
    """Claims about Figs. phsresult and dfsresult, on the params' trace cases."""
    exp = params.experiment
    cases = {(a, f): _case(phys, a, f) for a, f in exp.trace_cases_Nm_Hz}
    low_f, high_f = min(f for _, f in exp.trace_cases_Nm_Hz), max(f for _, f in exp.trace_cases_Nm_Hz)
    hi, lo = max(a for a, _ in exp.trace_cases_Nm_Hz), min(a for a, _ in exp.trace_cases_Nm_Hz)
    return [_ringing_claim(cases, hi, lo, low_f)] + _catch_up_claims(cases, hi, lo, high_f), cases, low_f


def _ringing_claim(cases, hi, lo, low_f):
    """Fig. phsresult (a)-(b): higher frequency oscillation at the larger torque amplitude."""

    def ringing(c):
        s = _steady(c)
        P = max(int(c["steady_periods"][0]), 1)
        h = _harmonics(s["tau_hb_Nm"])
        k = int(np.argmax(h[2 * P :]) + 2 * P)  # strongest component above the fundamental's neighbourhood
        return k / P * c["freq_Hz"][0], h[k] / h[P]

    a_case, b_case = cases.get((hi, low_f)), cases.get((lo, low_f))
    quote = "Comparing (a) and (b), higher frequency oscillation occurred with larger torque amplitude."
    if a_case is None or b_case is None or hi == lo:
        return claim(
            "fig:phsresult",
            quote,
            "not testable",
            "the params have no pair of trace cases at two amplitudes and one frequency",
            "",
            "",
        )
    (fa, ra), (fb, rb) = ringing(a_case), ringing(b_case)
    return claim(
        "fig:phsresult",
        quote,
        "reproduced" if fa > fb else "not reproduced",
        f"strongest steady-state component of tau_hb above the fundamental: {fa:.1f} Hz ({100 * ra:.0f} % of the fundamental) at +-{hi:g} N m, {fb:.1f} Hz ({100 * rb:.0f} %) at +-{lo:g} N m, both at {low_f:g} Hz",
        f"the steady state of panels (a) and (b), {low_f:g} Hz",
        "the ringing frequency is higher at the larger amplitude",
    )


def _catch_up_claims(cases, hi, lo, high_f):
    """Fig. phsresult (c)-(d): the output's delay and catching up at the larger amplitude, not at the smaller."""
    out = []
    c_case, d_case = cases.get((hi, high_f)), cases.get((lo, high_f))
    quote_c = "In (c), the output torque has a delay at the beginning of the period but still catches up at the peak of input torque."
    quote_d = (
        f"However, the actuator couldn't keep up with +-{lo:g} Nm input torque amplitude at the same frequency (d)."
    )
    if c_case is None or d_case is None:
        out.append(
            claim(
                "fig:phsresult",
                quote_c,
                "not testable",
                "no trace case at the larger amplitude and the higher frequency",
                "",
                "",
            )
        )
        out.append(
            claim(
                "fig:phsresult",
                quote_d,
                "not testable",
                "no trace case at the smaller amplitude and the higher frequency",
                "",
                "",
            )
        )
        return out
    s = _steady(c_case)
    n = s["t_s"].size
    P = max(int(c_case["steady_periods"][0]), 1)
    # the fundamental's phase lag of tau_hb behind tau_act: the delay
    X_in, X_out = np.fft.rfft(s["tau_act_Nm"])[P], np.fft.rfft(s["tau_hb_Nm"])[P]
    lag_deg = float(np.degrees(np.angle(X_in / X_out)) % 360)
    # at each input peak, the output against the input's peak value
    peaks = np.flatnonzero(np.isclose(s["tau_act_Nm"], hi, rtol=1e-3))
    at_peak = s["tau_hb_Nm"][peaks] / hi if peaks.size else np.array([np.nan])
    overshoot = float(np.max(np.abs(s["tau_hb_Nm"])) / hi)
    delay = lag_deg > 5.0 and lag_deg < 180.0
    # catching up is meeting the input at its peak, not passing it: an output
    # that swings past the input's peak is a resonance, which the claim does not describe
    catches = bool(np.all(np.abs(at_peak - 1) <= CATCH_UP_TOLERANCE) and overshoot <= 1 + CATCH_UP_TOLERANCE)
    verdict = "reproduced" if delay and catches else ("partly" if delay or catches else "not reproduced")
    out.append(
        claim(
            "fig:phsresult",
            quote_c,
            verdict,
            f"at +-{hi:g} N m, {high_f:g} Hz (steady state, {P} period{'s' if P > 1 else ''}, {n} samples): the output's fundamental lags the input's by {lag_deg:.0f} deg "
            f"({lag_deg / 360 / high_f * 1e3:.1f} ms); at the input's peak the output is {_span_x(at_peak)} the input peak; its own peak is {overshoot:.2f} x"
            + ("" if catches or overshoot <= 1 + CATCH_UP_TOLERANCE else ": it does not catch up, it overshoots"),
            "the steady state of panel (c); the paper's panel shows the start-up",
            f"a delay: fundamental lag between 5 and 180 deg; catching up: the output at the input's peak within {100 * CATCH_UP_TOLERANCE:.0f} % of the input peak, and its own peak no more than {100 * CATCH_UP_TOLERANCE:.0f} % above it",
        )
    )
    pd = float(np.max(np.abs(_steady(d_case)["tau_hb_Nm"])) / lo)
    out.append(
        claim(
            "fig:phsresult",
            quote_d,
            "reproduced" if pd < 1.0 else "not reproduced",
            f"steady-state peak of tau_hb is {pd:.3f} x the input peak at +-{lo:g} N m, {high_f:g} Hz",
            "the steady state of panel (d)",
            "the output's peak below the input's",
        )
    )
    return out


def centre_claim(cases, dfs, low_f):
    quote = "The simulation results are not completely matched especially when high-frequency oscillations occur, but still, the output of the describing function changes with following the center of the oscillation."
    rows = []
    for (a, f), pc in cases.items():
        dc = _case(dfs, a, f)
        if pc is None or dc is None:
            continue
        sp, sd = _steady(pc), _steady(dc)
        P = max(int(pc["steady_periods"][0]), 1)
        first = _harmonics(sp["tau_hb_Nm"])[P]
        rows.append((a, f, float(np.max(np.abs(sd["tau_hb_Nm"])) / first)))
    if not rows:
        return claim("fig:dfsresult", quote, "not testable", "no trace cases", "", "")
    ok = [abs(r - 1) <= CENTRE_TOLERANCE for _, _, r in rows]
    low = [o for (a, f, _), o in zip(rows, ok) if f == low_f]
    verdict = "reproduced" if all(ok) else ("partly" if any(ok) else "not reproduced")
    return claim(
        "fig:dfsresult",
        quote,
        verdict,
        "DF output amplitude / first harmonic of the physical output (steady state): "
        + ", ".join(f"{r:.2f} at +-{a:g} N m {f:g} Hz" for a, f, r in rows),
        f"holds in {sum(ok)} of {len(ok)} panels judged: "
        + (
            f"the {len(low)} at {low_f:g} Hz, where the physical output rings around a slow sinusoid"
            if low and all(low) and sum(ok) == len(low)
            else ", ".join(f"+-{a:g} N m {f:g} Hz" for (a, f, _), o in zip(rows, ok) if o) or "none"
        ),
        f"every panel within {100 * CENTRE_TOLERANCE:.0f} % of the physical output's first harmonic",
    )


def sweep_claims(params, fa_p, fa_d):
    """Claims about Figs. fa_phs and fa_dfs, under both gain definitions."""
    amps = params.experiment.torque_amplitudes_Nm
    out = []
    measured = {}
    for model, table in (("physical", fa_p), ("describing_function", fa_d)):
        for gain, (column, _) in GAINS.items():
            crossings, drops, outside = [], [], []
            for a in amps:
                f, g = _sweep(table, a, column, model)
                fc, status = zero_crossing(f, g, "interpolated")
                crossings.append(fc)
                if status != "found":
                    outside.append(f"+-{a:g} N m ({CROSSING_STATUSES[status].split(':')[0]})")
                j = np.searchsorted(f, fc) if np.isfinite(fc) else None
                drops.append(float(g[j - 1] - g[j]) if j is not None and 0 < j < f.size else np.nan)
            measured[model, gain] = (np.array(crossings), np.array(drops), outside)

    def text(model, values, unit, digits=1):
        parts = []
        for gain, (_, words) in GAINS.items():
            x = measured[model, gain][values]
            parts.append(f"{words}: " + ", ".join(_hz(v, digits) for v in x) + f" {unit}")
        return "; ".join(parts) + f" for +-{amps[0]:g} ... +-{amps[-1]:g} N m"

    def verdict_of(flags):
        return "reproduced" if all(flags.values()) else ("partly" if any(flags.values()) else "not reproduced")

    rising = {g: bool(np.all(np.diff(measured["physical", g][0]) > 0)) for g in GAINS}
    out.append(
        claim(
            "fig:fa_phs",
            "As we mentioned, the saturation frequency varies through the torque amplitude.",
            verdict_of(rising),
            "0 dB crossing, " + text("physical", 0, "Hz"),
            _which(rising),
            "the 0 dB crossing rises with every amplitude step",
        )
    )
    sudden = {g: bool(np.all(measured["physical", g][1] > SUDDEN_DROP_DB)) for g in GAINS}
    out.append(
        claim(
            "fig:fa_phs",
            "Note that the gains are immediately dropped below 0 dB after the natural frequencies, unlike linear stiffness.",
            verdict_of(sudden),
            "drop across the 0 dB crossing within one step of the finest grid, " + text("physical", 1, "dB"),
            _which(sudden),
            f"a drop of more than {SUDDEN_DROP_DB:g} dB at every amplitude",
        )
    )
    smooth = {g: bool(np.all(measured["describing_function", g][1] < NO_DROP_DB)) for g in GAINS}
    out.append(
        claim(
            "fig:fa_dfs",
            f"Compared to {fig_number('fa_phs')}, the gain has no sudden drop after natural frequency because of approximation.",
            verdict_of(smooth),
            "drop across the 0 dB crossing within one step of the finest grid, the paper's DF, "
            + text("describing_function", 1, "dB", 2),
            _which(smooth),
            f"a drop of less than {NO_DROP_DB:g} dB at every amplitude",
        )
    )
    return out


def _which(flags):
    """The condition in words: under which gain definition a claim holds."""
    held = [GAINS[g][1] for g, ok in flags.items() if ok]
    if len(held) == len(flags):
        return "under both gain definitions"
    return ("holds under " + " and ".join(held) + " only") if held else "under neither gain definition"


def table2_claim(t2, amps, mixed):
    """Table II, like for like: the verdict sentence, and the rows behind it; ``mixed``: mixed_definitions."""
    phys = t2["reproduced_Hz"][t2["model"] == "physical"]
    df = t2["reproduced_Hz"][t2["model"] == "describing_function"]
    grid = float(t2["grid_step_Hz"][0])
    verdict, sentence = agreement_verdict(phys, df, amps, stated_method(grid))
    return claim(
        "tab:zcf",
        f"Since the difference between these zero crossing frequencies is within +-{CLAIMED_AGREEMENT_HZ:g} Hz, the describing function derived in this paper is considered to capture the dynamic behaviors.",
        verdict,
        sentence + (f" {mixed}" if mixed else ""),
        f"both models under one definition: the paper's eq. (gain) and eq. (df), with the {grid:g} Hz grid and the first frequency below 0 dB after the peak "
        "as the reproduction's choice, for the paper gives neither (results/table2.md: the sensitivity to the definition)",
        f"|physical - DF| <= {CLAIMED_AGREEMENT_HZ:g} Hz at every amplitude, one definition for both",
    )


def derivation_claims(deriv):
    """The paper's mathematics: what results/derivations.md found, counted."""
    verdicts = [f["verdict"] for f in deriv]
    errata = [f for f in deriv if f["verdict"] == "discrepancy"]
    mac = next((f for f in deriv if f["label"] == "mac"), None)
    out = [
        claim(
            "sec:dfnsee",
            f"From {eq('fe2')} - {eq('f2')}, tau_ns could be represented by using describing function N_tau(A) as {eq('df')}.",
            "reproduced" if next(f["verdict"] for f in deriv if f["label"] == "df") == "exact" else "not reproduced",
            f"SymPy re-derives every step of Secs. II-III: {verdicts.count('exact')} exact, {verdicts.count('approximation')} approximation(s), "
            f"{len(errata)} errata ("
            + ", ".join(f"eq. ({f['label']}): {f['kind']}" for f in errata)
            + "); eq. (df) itself is exact for the law of eq. (mac)",
            "for eq. (mac)'s law; results/derivations.md",
            "each step proven by SymPy identities",
        )
    ]
    if mac is not None:
        out.append(maclaurin_claim(mac))
    return out


def maclaurin_claim(mac):
    """Eq. (mac) as "the Maclaurin expansion" of eq. (tns), judged by derivations.md's finding for it.

    Exact: reproduced. A misnomer (derivations/maclaurin.py: the series agree
    at the leading order and differ after it): partly, for eq. (mac) is
    the approximation the paper uses, "under certain conditions" (small
    theta), but not the series it is called. Any other discrepancy, or an
    unproven step: not reproduced.
    """
    quote = f"{eq('tns')} can be expressed by using Maclaurin expansion under certain conditions as {eq('mac')}."
    if mac["verdict"] == "exact":
        return claim(
            "sec:dfnsee",
            quote,
            "reproduced",
            "eq. (mac) is the Maclaurin series of eq. (tns) (results/derivations.md)",
            "as a series in theta",
            "eq. (mac) equals the Maclaurin series of eq. (tns) to its order",
        )
    misnomer = mac["verdict"] == "discrepancy" and mac.get("kind") == "misnomer"
    return claim(
        "sec:dfnsee",
        quote,
        "partly" if misnomer else "not reproduced",
        "eq. (mac) agrees with eq. (tns) at theta^3 and differs at theta^5: a rational approximation exact to leading order "
        "(small deflections, the paper's 'certain conditions'), not the Maclaurin series it is called (results/derivations.md, a misnomer)"
        if misnomer
        else f"results/derivations.md finds eq. (mac) {mac['verdict']}"
        + (f" ({mac['kind']})" if mac.get("kind") else ""),
        "as an approximation of eq. (tns) for small theta: holds; as its Maclaurin series: does not"
        if misnomer
        else "as a series in theta",
        "reproduced: eq. (mac) is the series; partly: it agrees at the leading order only (a misnomer); not reproduced: otherwise",
    )


def beyond(params, results):
    """The headline numbers of the beyond-the-paper results."""
    bw, folds, acc, ctrl = stage.read_inputs(results, "bandwidth.csv", "folds.csv", "dfaccuracy.csv", "controller.csv")
    hb = bw["method"] == "multiharmonic"

    def span(x):
        x = np.asarray(x, dtype=float)
        x = x[np.isfinite(x)]
        return [float(x.min()), float(x.max())] if x.size else None

    mh = folds["method"] == "multiharmonic"
    band = folds["jump_down_Hz"][mh] - folds["jump_up_Hz"][mh]
    design = acc["in_design_range"] == "true"
    out = {
        "nfr": {
            "guaranteed_Hz": span(bw["guaranteed_Hz"][hb & (bw["guaranteed_status"] == "found")]),
            "best_case_Hz": span(bw["best_case_Hz"][hb & (bw["best_case_status"] == "found")]),
            "hysteresis_band_Hz": span(band),
            "amplitudes_found": int(np.sum(hb & (bw["guaranteed_status"] == "found"))),
            "every_family_holds": int(np.sum(hb & (bw["every_family_status"] == "holds"))),
            "every_family_lowered": int(np.sum(hb & (bw["every_family_status"] == "lowered"))),
            "amplitudes": int(hb.sum()),
        },
        "dfaccuracy": {
            "law_error_design_range": span(np.abs(acc["law_rel_error"][design])),
            "df_error_design_range": span(np.abs(acc["df_rel_error"][design])),
            "law_error_to_peak": float(np.nanmax(np.abs(acc["law_rel_error"]))),
            "df_error_to_peak": float(np.nanmax(np.abs(acc["df_rel_error"]))),
        },
        "control": {},
    }
    for c in np.unique(ctrl["controller"]):
        sel = ctrl["controller"] == c
        out["control"][str(c)] = {
            "bandwidth_3dB_Hz": span(ctrl["bandwidth_3dB_Hz"][sel]),
            "rms_error_rel": span(ctrl["rms_error_rel"][sel]),
            "phase_margin_deg": span(ctrl["phase_margin_deg"][sel]),
            "gain_margin_dB": span(ctrl["gain_margin_dB"][sel][np.isfinite(ctrl["gain_margin_dB"][sel])]),
            "diverged": int(np.sum(ctrl["closed_loop"][sel] == "diverged")),
            "bandwidth_peak_torque_Nm": span(ctrl["bandwidth_peak_torque_Nm"][sel]),
            "bandwidth_rms_torque_Nm": span(ctrl["bandwidth_rms_torque_Nm"][sel]),
            "bandwidth_peak_speed_rad_s": span(ctrl["bandwidth_peak_speed_rad_s"][sel]),
            "bandwidth_saturated_share": span(ctrl["bandwidth_saturated_share"][sel]),
            "peak_gain_dB": span(ctrl["peak_gain_dB"][sel]),
        }
    motor = params.motor
    out["motor"] = (
        None
        if motor is None
        else {
            "peak_torque_Nm": motor.peak_torque,
            "continuous_torque_Nm": motor.continuous_torque,
            "speed_rule": motor.speed_rule,
            "speed_rad_s": motor.max_speed if motor.max_speed is not None else motor.no_load_speed,
        }
    )
    out["largest_input_Nm"] = float(max(params.experiment.torque_amplitudes_Nm))
    out["deliverable"] = _deliverable_numbers(
        stage.read_inputs(results, "deliverable_torque.csv")[0], out["largest_input_Nm"]
    )
    return out


def _deliverable_numbers(d, tau_max):
    """The deliverable torque's headline: the frequency spans where the guaranteed output holds tau_max, and what bounds it."""
    f, holds = d["freq_Hz"], d["guaranteed_Nm"] >= tau_max
    edges = np.flatnonzero(np.diff(np.concatenate([[0], holds.astype(int), [0]])))
    spans = [[float(f[a]), float(f[b - 1])] for a, b in zip(edges[0::2], edges[1::2])]
    limits, counts = np.unique(d["guaranteed_limit"], return_counts=True)
    return {
        "holds_Hz": spans,
        "range_Hz": [float(f[0]), float(f[-1])],
        "guaranteed_Nm": [float(np.nanmin(d["guaranteed_Nm"])), float(np.nanmax(d["guaranteed_Nm"]))],
        "limits": {str(k): int(n) for k, n in zip(limits, counts)},
        "incomplete": int(np.sum(d["status"] != "ok")),
    }


def build(params, results):
    paper = PAPER
    op, chara, phys, dfs, t2, fa_p, fa_d, bw = stage.read_inputs(
        results,
        "operating_points.csv",
        "nseechara.csv",
        "phsresult.csv",
        "dfsresult.csv",
        "table2.csv",
        "fa_phs.csv",
        "fa_dfs.csv",
        "bandwidth.csv",
    )
    deriv = json.loads((results / "derivations.json").read_text())["findings"]
    amps = np.array(params.experiment.torque_amplitudes_Nm)
    hb = bw["method"] == "multiharmonic"
    steady = {
        float(a): (float(g), s)
        for a, g, s in zip(bw["amplitude_Nm"][hb], bw["guaranteed_Hz"][hb], bw["guaranteed_status"][hb])
    }

    claims = derivation_claims(deriv)
    dk = np.diff(chara["k_exact_Nm_per_rad"])
    claims.append(
        claim(
            "fig:nseechara",
            "The stiffness gradually increases with respect to the deflection angle.",
            "reproduced" if np.all(dk > 0) else "not reproduced",
            f"k_ns rises from {chara['k_exact_Nm_per_rad'][0]:.3g} to {chara['k_exact_Nm_per_rad'][-1]:.3g} N m/rad over 0-{chara['theta_rad'][-1]:.3f} rad, {'monotonically' if np.all(dk > 0) else 'not monotonically'}",
            "over the design range (up to the deflection at the largest torque amplitude)",
            "k_ns strictly increasing",
        )
    )
    claims.append(design_claim(op, paper, steady))
    traced, cases, low_f = trace_claims(params, phys, dfs)
    claims += traced
    claims += sweep_claims(params, fa_p, fa_d)
    claims.append(centre_claim(cases, dfs, low_f))
    mixed = mixed_definitions(stage.read_inputs(results, "table2_interpretations.csv")[0], amps)
    table2 = table2_claim(t2, amps, mixed)
    claims.append(table2)
    claims.append(
        claim(
            "sec:applicability",
            f"The LPV nature of {eq('lpv')} facilitates real-time adaptation to the parameter A, ensuring optimal performance over its entire range.",
            "not testable",
            "the paper designs no controller; beyond it, a PID scheduled on A by pole placement is compared with a fixed-gain one on the exact model (results/controller.csv)",
            "no H-infinity design is given to test",
            "",
        )
    )
    doc = {
        "params": params.source,
        "claims": claims,
        "table2_sentence": table2["evidence"],
        "table2_verdict": table2["verdict"],
        "table2_mixed": mixed,
        "beyond": beyond(params, results),
    }
    return {"claims.json": json.dumps(doc, indent=1) + "\n"}


if __name__ == "__main__":
    stage.main(build)
