"""Stage: folds, jumps and the steady-state bandwidth (beyond the paper).

Reads the balances (nfr_branches.csv), the stepped sweeps
(stepped_sweeps.csv, stepped_jumps.csv), the from-rest sweeps of the
simulation stage (fa_phs.csv, fa_dfs.csv), Table II (table2.csv) and the
backbones (backbones.csv), and writes

- ``folds.csv``: per amplitude and method, the jump-down and jump-up
  frequencies. For a balance, the saddle-node folds of its main resonance:
  jump-down the fold of highest gain, jump-up the next fold along the branch.
  For a stepped sweep, the middle of the fine step in which it jumped
  (the first jump in its direction). For the from-rest response, the middle
  of the finest grid step across which its steady state jumps down.
- ``bandwidth.csv``: per amplitude and balance, the guaranteed and the
  best-case 0 dB bandwidth (below).
- ``nfr.md``: which frequency to call the bandwidth at each amplitude, and
  how far the paper's static-A DF is from the steady state; the backbone
  curves (backbones.csv) against the paper's natural frequency.

The folds and bandwidths are pipeline.solvers.bandwidth's: "guaranteed",
the highest frequency up to which every stable steady state has a gain of
at least 0 dB (so whatever the history); "best case", the highest frequency
at which some stable steady state still has. The report's prose is
pipeline.stages.steady_state_report's.
"""

import math

import numpy as np

from pipeline.build import stage
from pipeline.model.result_names import BRANCH_METHODS, PAPER_DF
from pipeline.solvers.bandwidth import (
    FOLD_METHODS,
    balance_folds,
    branch_bandwidths,
    capped_amplitudes,
    every_family,
    from_rest_jump,
    select_rows,
    sweep_jump,
)
from pipeline.solvers.crossings import zero_crossing
from pipeline.stages import steady_state_report

WRITES = {
    "folds.csv": "per amplitude and method (`df_maclaurin`, `df_exact`, `multiharmonic`, `sweep_up`, `sweep_down`, `from_rest`): `jump_down_Hz`, `jump_up_Hz`, each with its status (`found`; `none_in_range`; `above_range`/`below_range`: the branch leaves the sweep range there and comes back; `torque_peak`: the branch reaches the torque-peak deflection first; `not_applicable`; `not_found`)",
    "bandwidth.csv": "per amplitude and balance: the guaranteed and the best-case steady-state 0 dB bandwidth, each with its status (as in `folds.csv`, and `no_stable_state`; `torque_peak` keeps the value of the states inside the static range), and for the harmonic balance the guaranteed bandwidth over every orbit family found (`every_family_Hz`, `every_family_status`: `holds`, no stable asymmetric or subharmonic state under it is below 0 dB; `holds_continued`, the same over the families continued, where the build's cap left some uncontinued (`capped` in the ranges tables); `lowered`, the lowest frequency of one that is; the guaranteed bandwidth's status where it has none; `not_applicable` for the DF balances)",
    "nfr.md": "the steady-state bandwidth at each amplitude (guaranteed and best case), the hysteresis band, what lies outside the computed range and what to change, every method's folds, the backbone curves against the paper's natural frequency, where higher harmonics and symmetry breaking matter",
}
READS = (
    "nfr_branches.csv",
    "nfr_pieces.csv",
    "stepped_sweeps.csv",
    "stepped_jumps.csv",
    "stepped_drift.csv",
    "fa_phs.csv",
    "fa_dfs.csv",
    "table2.csv",
    "backbones.csv",
    "fold_curves.csv",
    "bandwidth_curves.csv",
    "bifurcations.csv",
    "subharmonics.csv",
    "subharmonic_ranges.csv",
    "asymmetric.csv",
    "asymmetric_ranges.csv",
)


def _folds(amps, branches, pieces, jumps, phs, f_min, f_max):
    """{(amplitude, method): ((jump_down_Hz, status), (jump_up_Hz, status))}, and folds.csv's text."""
    folds = {
        k: [] for k in ("amplitude_Nm", "method", "jump_down_Hz", "jump_down_status", "jump_up_Hz", "jump_up_status")
    }
    found = {}
    for a in amps:
        for m in BRANCH_METHODS:
            found[a, m] = amplitude_folds(branches, pieces, a, m, f_min, f_max)
        na = (math.nan, "not_applicable")
        found[a, "sweep_up"] = (sweep_jump(jumps, a, "up"), na)
        found[a, "sweep_down"] = (na, sweep_jump(jumps, a, "down"))
        found[a, "from_rest"] = (from_rest_jump(phs, a), na)
        for m in FOLD_METHODS:
            (down, down_s), (up, up_s) = found[a, m]
            for k, v in zip(folds, (a, m, down, down_s, up, up_s)):
                folds[k].append(v)
    return found, stage.csv_text({k: np.array(v) for k, v in folds.items()})


def _amplitude_rows(amps, branches, pieces, dfs, table2, f_min, f_max):
    """Per amplitude: the paper's static-A DF crossing, every balance's bandwidths and Table II's values."""
    # the paper's static-A DF model (eq. df at A from eq. nr): its steady state is eq. (lpv)
    fine = dfs["grid_step_Hz"] == dfs["grid_step_Hz"].min()
    paper_df = {
        k: v[fine & (dfs["stiffness"] == PAPER_DF[0]) & (dfs["inversion"] == PAPER_DF[1])] for k, v in dfs.items()
    }
    rows = []
    for a in amps:
        c = select_rows(paper_df, amplitude_Nm=a)
        order = np.argsort(c["freq_Hz"])
        static = zero_crossing(c["freq_Hz"][order], c["gain_steady_dB"][order], "interpolated")
        t2 = select_rows(table2, amplitude_Nm=a)
        paper = {m: float(t2["paper_Hz"][t2["model"] == m][0]) for m in ("physical", "describing_function")}
        rows.append(dict(a=a, static=static, bw=balance_bandwidths(branches, pieces, a, f_min, f_max), paper=paper))
    return rows


def amplitude_folds(branches, pieces, a, method, f_min, f_max):
    """((jump_down_Hz, status), (jump_up_Hz, status)) of one balance at amplitude ``a``: folds.csv's row."""
    branch = select_rows(branches, method=method, amplitude_Nm=a)
    return balance_folds(branch, select_rows(pieces, method=method, amplitude_Nm=a), f_min, f_max)


def balance_bandwidths(branches, pieces, a, f_min, f_max):
    """{method: ((guaranteed_Hz, status), (best_case_Hz, status))} of every balance at amplitude ``a``."""
    return {
        m: branch_bandwidths(
            select_rows(branches, method=m, amplitude_Nm=a), select_rows(pieces, method=m, amplitude_Nm=a), f_min, f_max
        )
        for m in BRANCH_METHODS
    }


def bandwidth_columns(rows, asym, subharmonics, asym_ranges, sub_ranges):
    """bandwidth.csv's columns: per amplitude and balance (``rows``: each with ``a`` and ``bw``, balance_bandwidths), the two bandwidths and, for the harmonic balance, over every family."""
    bw = {
        k: []
        for k in (
            "amplitude_Nm",
            "method",
            "guaranteed_Hz",
            "guaranteed_status",
            "best_case_Hz",
            "best_case_status",
            "every_family_Hz",
            "every_family_status",
        )
    }
    capped = capped_amplitudes(asym_ranges, sub_ranges)
    for r in rows:
        for m in BRANCH_METHODS:
            (g, g_s), (b, b_s) = r["bw"][m]
            every = (
                every_family(r, asym, subharmonics, capped) if m == "multiharmonic" else (math.nan, "not_applicable")
            )
            for k, v in zip(bw, (r["a"], m, g, g_s, b, b_s, *every)):
                bw[k].append(v)
    return {k: np.array(v) for k, v in bw.items()}


def build(params, results):
    exp = params.experiment
    amps = exp.torque_amplitudes_Nm
    f_min, f_max = exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz
    t = dict(zip(READS, stage.read_inputs(results, *READS)))
    branches, pieces = t["nfr_branches.csv"], t["nfr_pieces.csv"]
    found, folds_csv = _folds(amps, branches, pieces, t["stepped_jumps.csv"], t["fa_phs.csv"], f_min, f_max)
    rows = _amplitude_rows(amps, branches, pieces, t["fa_dfs.csv"], t["table2.csv"], f_min, f_max)
    families = (t["asymmetric.csv"], t["subharmonics.csv"], t["asymmetric_ranges.csv"], t["subharmonic_ranges.csv"])
    return {
        "folds.csv": folds_csv,
        "bandwidth.csv": stage.csv_text(bandwidth_columns(rows, *families)),
        "nfr.md": steady_state_report.markdown(params, found, rows, t),
    }


if __name__ == "__main__":
    stage.main(build)
