"""nfr.md's sections on the orbit families beyond the symmetric one.

The asymmetric families born at the symmetry-breaking points, the
subharmonic families born at period doublings or reached from rest, and
whether the guaranteed bandwidth holds over every family found; each from
the tables the family stages wrote. A helper of pipeline.stages.steady_state's
report (pipeline.stages.steady_state_report), not a stage.
"""

import math

import numpy as np

from pipeline.build.markdown import fixed
from pipeline.model.result_names import POINT_STATUSES
from pipeline.solvers import orbit_families
from pipeline.solvers.bandwidth import (
    every_family,
    under_guaranteed,
)
from pipeline.solvers.harmonic_balance import HB_RTOL


def _stable_runs(points, on):
    """The stable runs along the family of points ``on``, as "f1-f2, f3-f4" [Hz] ("none" without one)."""
    runs = orbit_families.stable_runs(points["freq_Hz"][on], points["stable"][on] == "true")
    return ", ".join(f"{fixed(lo)}-{fixed(hi)}" for lo, hi in runs) or "none"


def asymmetric_section(points, ranges, rows):
    """The section on the asymmetric families (asymmetric.csv, asymmetric_ranges.csv)."""
    L = ["## Asymmetric families", ""]
    if not ranges["family"].size:
        return L + [
            "The symmetric orbit has no symmetry-breaking point at any amplitude: no asymmetric family is born.",
            "",
        ]
    L += [
        "Where a real Floquet multiplier of the symmetric orbit passes +1 away from a fold, orbits without its half-wave symmetry are born: a mean deflection and even harmonics. Each family is switched onto at its symmetry-breaking point (the null vector of the balance over every harmonic, in the even orders) and continued with its Floquet stability (`asymmetric.csv`) until it returns to the symmetric orbits. A family stands for two orbits, mirror images under theta(t) -> -theta(t + T/2), with the same gain and opposite means. Frequencies in Hz:",
        "",
        "| A_tau [N m] | family | born at | ends at | exists | stable (runs along the family) | largest mean deflection [rad] | gain [dB] | stable states below 0 dB under the guaranteed bandwidth |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    guaranteed = {r["a"]: r["bw"]["multiharmonic"][0][0] for r in rows}
    for i in range(ranges["family"].size):
        a, k = ranges["amplitude_Nm"][i], ranges["family"][i]
        if ranges["status"][i] == "capped":
            continue
        if ranges["status"][i] != "found":
            L.append(
                f"| {a:g} | {int(k)} | {fixed(ranges['born_Hz'][i])} | not started: {ranges['note'][i]} | | | | | |"
            )
            continue
        on = (points["amplitude_Nm"] == a) & (points["family"] == k)
        stable = on & (points["stable"] == "true")
        g = guaranteed.get(a, math.nan)
        below = int(np.sum(stable & under_guaranteed(points, g)))
        end = ranges["end"][i]
        gap = f", {ranges['rejoin_gap_Hz'][i]:.1e} Hz from it" if end == "rejoined" else ""
        ends = f"{fixed(ranges['ends_Hz'][i])} ({end}{gap})"
        stable_range = _stable_runs(points, on)
        gains = points["gain_dB"][on]
        L.append(
            f"| {a:g} | {int(k)} | {fixed(ranges['born_Hz'][i])} | {ends} | {fixed(ranges['from_Hz'][i])}-{fixed(ranges['to_Hz'][i])} | {stable_range} | "
            f"{np.max(np.abs(points['mean_rad'][on])):.3g} | {fixed(gains.min(), 1)} to {fixed(gains.max(), 1)} | {below} |"
        )
    return L + [
        "",
        "`rejoined`: the family returns to the symmetric orbits on another of their symmetry-breaking points (the gap is between that point and the crossing extrapolated from the family's last two orbits on the pitchfork's parabola).",
        "",
        *capped_sentence(
            ranges, "symmetry-breaking", "from the highest frequency down, nearest the primary resonance first"
        ),
    ]


def capped_sentence(ranges, kind, order):
    """The sentence on a ranges table's ``capped`` rows: how many points per amplitude were not continued, and the key to raise; none if there are none."""
    capped = ranges["status"] == "capped"
    if not capped.any():
        return []
    per = "; ".join(
        f"+-{a:g} N m: {int(np.sum(capped & (ranges['amplitude_Nm'] == a)))} from {fixed(ranges['born_Hz'][capped & (ranges['amplitude_Nm'] == a)].min())} to {fixed(ranges['born_Hz'][capped & (ranges['amplitude_Nm'] == a)].max())} Hz"
        for a in np.unique(ranges["amplitude_Nm"][capped])
    )
    return [
        f"Not continued ({int(capped.sum())} {kind} points, status `capped`): the build budget continues at most `continuation.max_families_per_amplitude` families per amplitude, tried {order} ({per}). The families they would start are not searched: raise the key in the params file's `[continuation]` table to search them.",
        "",
    ]


def _family_checks(asym, subharmonics):
    """A line per family table: its points' statuses and largest residual and omitted harmonic."""
    L = []
    for name, table in (("asymmetric.csv", asym), ("subharmonics.csv", subharmonics)):
        if not table["status"].size:
            continue
        counts = ", ".join(
            f"{int(np.sum(table['status'] == k))} {k}" for k in POINT_STATUSES if np.any(table["status"] == k)
        )
        L.append(
            f"- {name}: {table['status'].size} points ({counts}), largest residual {np.max(table['residual']):.1e} and omitted harmonic {np.max(table['omitted']):.1e} (relative to A_tau; `truncated`: above {HB_RTOL:g} at the largest harmonic count)."
        )
    return L


def over_every_family_section(rows, asym, subharmonics, asym_ranges, sub_ranges):
    """The verdict: does the guaranteed bandwidth hold over every family found, amplitude by amplitude."""
    L = ["## Over every family found", ""] + _family_checks(asym, subharmonics) + [""]
    capped = int(np.sum(asym_ranges["status"] == "capped") + np.sum(sub_ranges["status"] == "capped"))
    if capped:
        L += [
            f"The verdict below covers the families continued: {capped} bifurcation points were left uncontinued by `continuation.max_families_per_amplitude` (status `capped`, above), and their families could lower the guaranteed bandwidth where this does not say so.",
            "",
        ]
    lowered = []
    for r in rows:
        f, status = every_family(r, asym, subharmonics)
        if status == "lowered":
            lowered.append(
                f"+-{r['a']:g} N m: a stable asymmetric or subharmonic state below 0 dB from {fixed(f)} Hz, under the guaranteed {fixed(r['bw']['multiharmonic'][0][0])} Hz"
            )
    if lowered:
        return L + [
            "The guaranteed bandwidth does not hold over every family found (`every_family_Hz` in `bandwidth.csv`): "
            + "; ".join(lowered)
            + ". Up to those frequencies it does.",
            "",
        ]
    return L + [
        "No stable asymmetric or subharmonic state found has a gain below 0 dB under the guaranteed bandwidth, at any amplitude: the guaranteed bandwidth holds over every orbit family found (the symmetric orbit, the asymmetric families and the subharmonic families of `subharmonic_ranges.csv`). Families no time-domain run reaches and no bifurcation of these leads to are not searched.",
        "",
    ]


def subharmonic_section(points, ranges, rows):
    """The section on the subharmonic families (subharmonics.csv, subharmonic_ranges.csv), and whether they move the guaranteed bandwidth."""
    L = ["## Subharmonic families", ""]
    if not ranges["nu"].size:
        return L + [
            "No orbit family doubles its period, and no run from rest settles on a subharmonic orbit: no subharmonic family was continued.",
            "",
        ]
    L += [
        "The 1:nu families, orbits repeating after nu input periods, by harmonic balance of the exact model at the base frequency omega/nu, continued in frequency through their folds, with their Floquet stability (`subharmonics.csv`): the 1:2 families born where a multiplier of the symmetric orbit or of an asymmetric family passes -1 (branch switching, as at the symmetry-breaking points), and the families through the runs from rest that settle on a subharmonic orbit no such family covers. Frequencies in Hz:",
        "",
        "| A_tau [N m] | nu | family | origin | exists | stable (runs along the family) | from-rest runs on it | continuation | stable states below 0 dB under the guaranteed bandwidth |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    guaranteed = {r["a"]: r["bw"]["multiharmonic"][0][0] for r in rows}
    for i in range(ranges["nu"].size):
        a, nu = ranges["amplitude_Nm"][i], int(ranges["nu"][i])
        on = (points["amplitude_Nm"] == a) & (points["nu"] == nu) & (points["family"] == ranges["family"][i])
        stable = on & (points["stable"] == "true")
        below = int(np.sum(stable & under_guaranteed(points, guaranteed.get(a, math.nan))))
        status = ranges["status"][i]
        origin = (
            ranges["origin"][i].replace("period_doubling", "period doubling of the").replace("from_rest", "from rest")
        )
        if np.isfinite(ranges["born_Hz"][i]):
            origin += f" at {fixed(ranges['born_Hz'][i])}"
        rest = (
            f"{fixed(ranges['from_rest_from_Hz'][i])}-{fixed(ranges['from_rest_to_Hz'][i])}"
            if np.isfinite(ranges["from_rest_from_Hz"][i])
            else "none"
        )
        if status == "capped":
            continue
        if status != "found":
            L.append(
                f"| {a:g} | {nu} | {int(ranges['family'][i])} | {origin} | not started: {ranges['note'][i]} | | {rest} | | |"
            )
            continue
        L.append(
            f"| {a:g} | {nu} | {int(ranges['family'][i])} | {origin} | {fixed(ranges['from_Hz'][i])}-{fixed(ranges['to_Hz'][i])} | {_stable_runs(points, on)} | {rest} | {ranges['ends'][i]} | {below} |"
        )
    return L + [
        "",
        "A stable subharmonic state with a gain below 0 dB under the guaranteed bandwidth would lower it; the last column counts them. `rejoined`: the 1:2 family returns to the orbit it doubled at another period-doubling point; `closed`: an isola, bounded by its folds.",
        "",
        *capped_sentence(
            ranges,
            "period-doubling",
            "the symmetric orbit's first, then each asymmetric family's, each orbit's from the highest frequency down",
        ),
    ]
