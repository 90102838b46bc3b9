"""Stage: the subharmonic orbit families: born at period doublings, and reached from rest (beyond the paper).

Two sources, per torque amplitude:

- **period doubling**: at each point where a Floquet multiplier of the
  symmetric orbit or of an asymmetric family passes -1 (nfr_orbits.json,
  asymmetric_orbits.json), the 1:2 family born there, by branch switching
  onto the balance at half the input frequency (pipeline.solvers.branch_switching),
  continued until it returns to the orbit it doubled; at most the params'
  continuation.max_families_per_amplitude of them per amplitude, over
  every orbit doubled in turn, the symmetric orbit first, then the
  asymmetric families in their order (branch_switching.from_points says
  which of one orbit's points),
  the points left being rows of status ``capped``;
- **from rest**: for each nu > 1 at which runs from rest settle on an orbit
  repeating after nu input periods (fa_phs.csv, ``steady_periods``) and
  that no family above already covers, the family through such a run, by
  harmonic balance at omega/nu and continuation in frequency
  (pipeline.solvers.subharmonic_orbits), through its folds: its existence range. The start
  is the run nearest the middle of those frequencies on the finest grid;
  where runs lie off that family, another starts from the middle of them
  (up to MAX_FAMILIES: ``family`` numbers them).

Each with its Floquet stability; their own folds and multiplier crossings
go to ``subharmonic_orbits.json`` for the shooting check
(pipeline.stages.bifurcations).

Writes ``subharmonics.csv`` (the families' points),
``subharmonic_ranges.csv`` (per family: its origin, its range, its stable
range, and the from-rest runs' range on it) and ``subharmonic_orbits.json``.
"""

import numpy as np

from pipeline.build import stage
from pipeline.solvers import branch_switching, orbit_families, subharmonic_orbits

WRITES = {
    "subharmonics.csv": "beyond the paper: the 1:nu subharmonic families of the exact model (`nu`: the orbit repeats after nu input periods; `family` numbers those of one amplitude and nu), per amplitude: in order along the family, the input frequency `freq_Hz`, the steady-state gain `gain_dB` (RMS over the orbit), `deflection_rad`, `mean_rad` (a_0; 0 for a half-wave symmetric orbit), `stable` (Floquet multipliers over nu T; true at a fold and at the period-doubling points a family is born at), `point` (`jump_down`/`jump_up` at a fold, `period_doubling` at those points), `harmonics` (multiples of omega/nu: odd ones for odd nu, every one for even nu), `critical_multiplier`, `residual` and `omitted` over A_tau, and `status` (`ok`, `truncated`, `residual` as in nfr_branches.csv)",
    "subharmonic_ranges.csv": "beyond the paper: per amplitude, nu and `family`, its `origin` (`period_doubling` of the `symmetric` orbit or of `asymmetric` family k, born at `born_Hz`; `from_rest`: through a settled from-rest run), its existence range (`from_Hz`, `to_Hz`: its lowest and highest point), how many runs of stable points it has (`stable_runs`; nfr.md lists them) and the lowest and highest frequency of its stable points (`stable_from_Hz`, `stable_to_Hz`), how many from-rest runs of the finest grid settle on it (`from_rest_runs`) and their range (`from_rest_from_Hz`, `from_rest_to_Hz`), how the continuation ended (`ends`: `rejoined` on another period-doubling point, `closed` (an isola), `range_end`, ...) and `status` (`found`; `not_started`: the start did not converge, `note` says why; `capped`: a period-doubling point not continued, the amplitude had continuation.max_families_per_amplitude such families already)",
    "subharmonic_orbits.json": "beyond the paper: the amplitudes searched (`amplitudes_Nm`) and the bifurcation points of the subharmonic families (folds, multiplier crossings away from them), with their coefficients at the base frequency omega/nu, for the shooting check in bifurcations.csv",
}
READS = ("fa_phs.csv", "nfr_orbits.json", "asymmetric_orbits.json")

POINT_COLUMNS = (
    "amplitude_Nm",
    "nu",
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
MAX_FAMILIES = 4  # from-rest starts per amplitude and nu
RANGE_COLUMNS = (
    "amplitude_Nm",
    "nu",
    "family",
    "origin",
    "born_Hz",
    "from_Hz",
    "to_Hz",
    "stable_runs",
    "stable_from_Hz",
    "stable_to_Hz",
    "from_rest_runs",
    "from_rest_from_Hz",
    "from_rest_to_Hz",
    "ends",
    "status",
    "note",
)


def _runs(phs):
    """{(amplitude, nu): from-rest frequencies [Hz]} of the settled subharmonic runs, finest grid."""
    fine = phs["grid_step_Hz"] == phs["grid_step_Hz"].min()
    out = {}
    for a, nu in sorted(set(zip(phs["amplitude_Nm"][fine], phs["steady_periods"][fine]))):
        if nu >= 2:
            out[float(a), int(nu)] = np.sort(
                phs["freq_Hz"][fine & (phs["amplitude_Nm"] == a) & (phs["steady_periods"] == nu)]
            )
    return out


def _doubling_starts(params, symmetric, asymmetric):
    """{(amplitude, origin): [(Problem, x, base omega)]} of the located period-doubling points, per orbit family doubled."""
    out = {}
    for name, orbits in (("symmetric", symmetric), ("asymmetric", asymmetric)):
        for r in orbits["bifurcation_points"]:
            if r["kind"] == "period_doubling" and r["located"]:
                origin = name if name == "symmetric" else f"asymmetric {r['family']}"
                out.setdefault((r["amplitude_Nm"], origin), []).append(orbit_families.from_record(params, r))
    return out


RANGE_DEFAULTS = dict(
    born_Hz=np.nan,
    from_Hz=np.nan,
    to_Hz=np.nan,
    stable_runs=0,
    stable_from_Hz=np.nan,
    stable_to_Hz=np.nan,
    from_rest_runs=0,
    from_rest_from_Hz=np.nan,
    from_rest_to_Hz=np.nan,
    ends="",
    status="found",
    note="",
)


def build(params, results):
    phs, symmetric, asymmetric = stage.read_inputs(results, *READS)
    exp = params.experiment
    omega_range = (2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz)
    tables = orbit_families.Tables(POINT_COLUMNS, RANGE_COLUMNS, RANGE_DEFAULTS)
    runs = _runs(phs)
    covered = {}  # (amplitude, nu): [(from_Hz, to_Hz)] of the families found
    cap = params.continuation.max_families_per_amplitude
    left = {}  # amplitude: families it may still start at period doublings

    # per amplitude the symmetric orbit first, then the asymmetric families in their order: the cap, where it binds,
    # leaves out the doublings of the orbits farthest from the primary one
    def primary_first(item):
        (a, origin), _ = item
        return a, origin != "symmetric", int(origin.split()[-1]) if origin != "symmetric" else 0

    for (a, origin), starts in sorted(_doubling_starts(params, symmetric, asymmetric).items(), key=primary_first):
        left.setdefault(a, cap)
        for i, fam in branch_switching.from_points(
            starts, "period_doubling", omega_range, params.nsee.peak_deflection, left[a]
        ):
            row = dict(
                origin=f"period_doubling {origin}", born_Hz=starts[i][0].forcing_order * starts[i][2] / (2 * np.pi)
            )
            if fam is None:
                tables.add(
                    dict(amplitude_Nm=a, nu=2 * starts[i][0].forcing_order),
                    dict(row, status="capped", note=orbit_families.capped_note(cap)),
                )
                continue
            left[a] -= 1
            if isinstance(fam, str):
                tables.add(
                    dict(amplitude_Nm=a, nu=2 * starts[i][0].forcing_order), dict(row, status="not_started", note=fam)
                )
                continue
            nu = fam["problem"].forcing_order
            on = runs.get((a, nu), np.zeros(0))
            f = orbit_families.input_freq_hz(fam)
            mine = on[(on >= f.min() - 1e-9) & (on <= f.max() + 1e-9)]
            row.update(
                ends=fam["end"],
                from_rest_runs=mine.size,
                **(dict(from_rest_from_Hz=mine.min(), from_rest_to_Hz=mine.max()) if mine.size else {}),
            )
            row = tables.add(dict(amplitude_Nm=a, nu=nu), row, fam)
            covered.setdefault((a, nu), []).append((row["from_Hz"], row["to_Hz"]))
    _from_rest_families(params, tables, runs, covered, omega_range)
    return stage.file_texts(tables.contents(*WRITES, exp.torque_amplitudes_Nm))


def _from_rest_families(params, tables, runs, covered, omega_range):
    """The families through the runs from rest that no family born at a period doubling covers, added to ``tables``."""
    for (a, nu), rest in runs.items():
        todo = rest[[not any(lo - 1e-9 <= f <= hi + 1e-9 for lo, hi in covered.get((a, nu), [])) for f in rest]]
        for _ in range(MAX_FAMILIES):
            if not todo.size:
                break
            # a family through the middle of the runs not yet on one
            f0 = float(todo[np.argmin(np.abs(todo - 0.5 * (todo[0] + todo[-1])))])
            on = todo == f0
            start = subharmonic_orbits.from_time_domain(params, a, f0, nu)
            if start is None:
                tables.add(
                    dict(amplitude_Nm=a, nu=nu),
                    dict(
                        origin="from_rest",
                        status="not_started",
                        note=f"the balance did not converge from the run at {f0:g} Hz",
                        from_rest_runs=1,
                        from_rest_from_Hz=f0,
                        from_rest_to_Hz=f0,
                    ),
                )
            else:
                problem, x, Omega = start
                fam = subharmonic_orbits.family(problem, x, Omega, tuple(w / nu for w in omega_range))
                f = orbit_families.input_freq_hz(fam)
                on |= (todo >= f.min() - 1e-9) & (todo <= f.max() + 1e-9)
                tables.add(
                    dict(amplitude_Nm=a, nu=nu),
                    dict(
                        origin="from_rest",
                        ends="/".join(fam["ends"]),
                        from_rest_runs=int(on.sum()),
                        from_rest_from_Hz=todo[on].min(),
                        from_rest_to_Hz=todo[on].max(),
                    ),
                    fam,
                )
            todo = todo[~on]


if __name__ == "__main__":
    stage.main(build)
