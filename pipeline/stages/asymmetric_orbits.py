"""Stage: the asymmetric orbit families born at the symmetry-breaking points (beyond the paper).

For each symmetry-breaking point of the multi-harmonic branches
(nfr_orbits.json), the family of orbits without half-wave symmetry that
branches off there, by branch switching and continuation over every
harmonic (pipeline.solvers.branch_switching), with its Floquet stability, its folds and
where it returns to the symmetric orbits. A family that ends on another
symmetry-breaking point of the same amplitude (within
branch_switching.REJOIN_RTOL of its frequency) accounts for that one too: no second family starts there.
At most the params' continuation.max_families_per_amplitude families are
continued per amplitude (branch_switching.from_points says which); the
points left are rows of status ``capped``. Each
family stands for two orbits, mirror images under
theta(t) -> -theta(t + T/2), with the same gain, deflection and
multipliers and opposite means.

Its own bifurcation points (folds, and multiplier crossings of -1 or +1
away from them) go to ``asymmetric_orbits.json`` for the shooting check
(pipeline.stages.bifurcations).

Writes ``asymmetric.csv`` (the families' points), ``asymmetric_ranges.csv``
(per family: where it is born and ends, and its stable range) and
``asymmetric_orbits.json``.
"""

import numpy as np

from pipeline.build import stage
from pipeline.solvers import branch_switching, orbit_families

WRITES = {
    "asymmetric.csv": "beyond the paper: the asymmetric orbit families (without half-wave symmetry: a mean and even harmonics), one per `family` of an amplitude, each standing for two mirror-image orbits; in order from the symmetry-breaking point it is born at: `freq_Hz`, `gain_dB` (RMS over the orbit), `deflection_rad` (max |theta|), `mean_rad` (the mean deflection of one of the two; the other's is its negative), `stable` (Floquet; true at the family's ends on the symmetric orbits and at a fold), `point` (`symmetry_breaking` at those ends, `jump_down`/`jump_up` at a fold), `harmonics` (orders 0 .. H-1), `critical_multiplier`, `residual` and `omitted` over A_tau, and `status` (`ok`, `truncated`, `residual` as in nfr_branches.csv)",
    "asymmetric_ranges.csv": "beyond the paper: per asymmetric family, the frequency of the symmetry-breaking point it is born at (`born_Hz`) and where it ends (`ends_Hz`, `end`: `rejoined` on another symmetry-breaking point; `crossed`: back on the symmetric orbits away from every one found; `range_end`, `torque_peak`, `stalled`, `points`: how its continuation stopped), its lowest and highest frequency (`from_Hz`, `to_Hz`), how many runs of stable points it has (`stable_runs`; nfr.md lists them) and the lowest and highest frequency of its stable points (`stable_from_Hz`, `stable_to_Hz`), `rejoin_gap_Hz` (the extrapolated crossing's distance from the nearest symmetry-breaking point, where it returned to the symmetric orbits), and `status` (`found`; `not_started`: branch switching failed, `note` says why; `capped`: not continued, the amplitude had continuation.max_families_per_amplitude families already)",
    "asymmetric_orbits.json": "beyond the paper: the amplitudes searched (`amplitudes_Nm`) and the bifurcation points of the asymmetric families (folds; multiplier crossings of -1, period doubling, or +1 away from a fold), with their coefficients over every order, for the shooting check in bifurcations.csv",
}
READS = ("nfr_orbits.json",)

POINT_COLUMNS = (
    "amplitude_Nm",
    "family",
    "freq_Hz",
    "gain_dB",
    "deflection_rad",
    "mean_rad",
    "stable",
    "point",
    "harmonics",
    "critical_multiplier",
    "residual",
    "omitted",
    "status",
)
RANGE_COLUMNS = (
    "amplitude_Nm",
    "family",
    "born_Hz",
    "ends_Hz",
    "end",
    "from_Hz",
    "to_Hz",
    "stable_runs",
    "stable_from_Hz",
    "stable_to_Hz",
    "rejoin_gap_Hz",
    "status",
    "note",
)


RANGE_DEFAULTS = dict(
    ends_Hz=np.nan,
    end="",
    from_Hz=np.nan,
    to_Hz=np.nan,
    stable_runs=0,
    stable_from_Hz=np.nan,
    stable_to_Hz=np.nan,
    rejoin_gap_Hz=np.nan,
    status="found",
    note="",
)


def build(params, results):
    (orbits,) = stage.read_inputs(results, *READS)
    exp = params.experiment
    omega_range = (2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz)
    tables = orbit_families.Tables(POINT_COLUMNS, RANGE_COLUMNS, RANGE_DEFAULTS)
    by_amplitude = {}
    for r in orbits["bifurcation_points"]:
        if r["kind"] == "symmetry_breaking" and r["located"]:
            by_amplitude.setdefault(r["amplitude_Nm"], []).append(orbit_families.from_record(params, r))
    cap = params.continuation.max_families_per_amplitude
    for a, starts in sorted(by_amplitude.items()):
        for i, fam in branch_switching.from_points(
            starts, "symmetry_breaking", omega_range, params.nsee.peak_deflection, cap
        ):
            row = dict(born_Hz=starts[i][2] / (2 * np.pi))
            if fam is None:
                tables.add(dict(amplitude_Nm=a), dict(row, status="capped", note=orbit_families.capped_note(cap)))
            elif isinstance(fam, str):
                tables.add(dict(amplitude_Nm=a), dict(row, status="not_started", note=fam))
            else:
                tables.add(
                    dict(amplitude_Nm=a),
                    dict(
                        row,
                        ends_Hz=orbit_families.input_freq_hz(fam)[-1],
                        end=fam["end"],
                        rejoin_gap_Hz=fam["rejoin_gap"] / (2 * np.pi),
                    ),
                    fam,
                )
    return stage.file_texts(tables.contents(*WRITES, exp.torque_amplitudes_Nm))


if __name__ == "__main__":
    stage.main(build)
