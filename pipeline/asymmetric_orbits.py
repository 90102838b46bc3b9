"""Stage: the asymmetric orbit families born at the symmetry-breaking points (beyond the paper).

For each symmetry-breaking point of the multi-harmonic branches
(nfr_orbits.json), the family of orbits without half-wave symmetry that
branches off there, by branch switching and continuation over every
harmonic (pipeline.asymmetric), with its Floquet stability, its folds and
where it returns to the symmetric orbits. A family that ends on another
symmetry-breaking point of the same amplitude (within
asymmetric.REJOIN_RTOL of its frequency) accounts for that one too: no second family starts there. Each
family stands for two orbits, mirror images under
theta(t) -> -theta(t + T/2), with the same gain, deflection and
multipliers and opposite means.

Its own bifurcation points (folds, and multiplier crossings of -1 or +1
away from them) go to ``asymmetric_orbits.json`` for the shooting check
(pipeline.bifurcations).

Writes ``asymmetric.csv`` (the families' points), ``asymmetric_ranges.csv``
(per family: where it is born and ends, and its stable range) and
``asymmetric_orbits.json``.
"""

import json
from dataclasses import replace

import numpy as np

from pipeline import asymmetric, multiharmonic, stage
from pipeline.describing import amplitude_from_torque
from pipeline.nfr_branches import RESIDUAL_TOL

WRITES = {
    "asymmetric.csv": "beyond the paper: the asymmetric orbit families (without half-wave symmetry: a mean and even harmonics), one per `family` of an amplitude, each standing for two mirror-image orbits; in order from the symmetry-breaking point it is born at: `freq_Hz`, `gain_dB` (RMS over the orbit), `deflection_rad` (max |theta|), `mean_rad` (the mean deflection of one of the two; the other's is its negative), `stable` (Floquet; true at the family's ends on the symmetric orbits and at a fold), `point` (`symmetry_breaking` at those ends, `jump_down`/`jump_up` at a fold), `harmonics` (orders 0 .. H-1), `critical_multiplier`, `residual` and `omitted` over A_tau, and `status` (`ok`, `truncated`, `residual` as in nfr_branches.csv)",
    "asymmetric_ranges.csv": "beyond the paper: per asymmetric family, the frequency of the symmetry-breaking point it is born at (`born_Hz`) and where it ends (`ends_Hz`, `end`: `rejoined` on another symmetry-breaking point; `crossed`: back on the symmetric orbits away from every one found; `range_end`, `torque_peak`, `stalled`, `points`: how its continuation stopped), its lowest and highest frequency (`from_Hz`, `to_Hz`), the lowest and highest frequency of its stable points (`stable_from_Hz`, `stable_to_Hz`; nfr.md lists the stable runs between), `rejoin_gap_Hz` (the extrapolated crossing's distance from the symmetry-breaking point it ends on), and `status` (`found`; `not_started`: branch switching failed, `note` says why)",
    "asymmetric_orbits.json": "beyond the paper: the bifurcation points of the asymmetric families (folds; multiplier crossings of -1, period doubling, or +1 away from a fold), with their coefficients over every order, for the shooting check in bifurcations.csv",
}
READS = ("nfr_orbits.json",)

POINT_COLUMNS = ("amplitude_Nm", "family", "freq_Hz", "gain_dB", "deflection_rad", "mean_rad", "stable", "point", "harmonics", "critical_multiplier", "residual", "omitted", "status")
RANGE_COLUMNS = ("amplitude_Nm", "family", "born_Hz", "ends_Hz", "end", "from_Hz", "to_Hz", "stable_from_Hz", "stable_to_Hz", "rejoin_gap_Hz", "status", "note")


def _point(params, record):
    """(symmetric Problem, x, omega) of a symmetry-breaking record of nfr_orbits.json."""
    nsee, a = params.nsee, record["amplitude_Nm"]
    x_ref = float(amplitude_from_torque(nsee.law("exact"), a))
    problem = multiharmonic.Problem(nsee, params.actuator.J_act, params.actuator.D_act, a, record["harmonics"], x_ref, 2 * np.pi * params.experiment.sweep_freq_max_Hz)
    return problem, np.array(record["coefficients"]), 2 * np.pi * record["freq_Hz"]


def _columns(fam):
    """The point columns of one family, and its multipliers' critical values."""
    p, X, omega = fam["problem"], fam["coefficients"], fam["omega"]
    mu = multiharmonic.floquet_multipliers(p, X, omega)
    critical = mu[np.arange(mu.shape[0]), np.argmax(np.abs(mu), axis=1)].real
    boundary = fam["point"] != ""
    residual = np.empty(omega.size)
    omitted = np.empty(omega.size)
    for i, (h, x, w) in enumerate(zip(fam["harmonics"], X, omega)):
        p_h = replace(p, harmonics=int(h))
        residual[i] = np.linalg.norm(multiharmonic.residual(p_h, x[: 2 * h], w)[0]) / p.A_tau
        omitted[i] = multiharmonic.omitted_harmonic(p_h, x[: 2 * h])
    return dict(
        freq_Hz=omega / (2 * np.pi),
        gain_dB=20 * np.log10(multiharmonic.gain_rms(p, X)),
        deflection_rad=multiharmonic.deflection_amplitude(p, X),
        mean_rad=asymmetric.mean_deflection(X),
        stable=np.where((np.abs(critical) < 1) | boundary, "true", "false"),
        point=fam["point"],
        harmonics=fam["harmonics"],
        critical_multiplier=critical,
        residual=residual,
        omitted=omitted,
        status=np.where(residual > RESIDUAL_TOL, "residual", np.where(omitted > multiharmonic.HB_RTOL, "truncated", "ok")),
    )


def bifurcation_points(fam, columns, amplitude_Nm):
    """The family's folds and multiplier crossings away from its ends, as nfr_orbits.json-like records."""
    p, X, omega, H = fam["problem"], fam["coefficients"], fam["omega"], fam["harmonics"]
    critical, kind = columns["critical_multiplier"], fam["point"]
    out = [
        dict(amplitude_Nm=float(amplitude_Nm), kind=str(kind[i]), freq_Hz=float(omega[i] / (2 * np.pi)), harmonics=int(H[i]), coefficients=X[i, : 2 * H[i]].tolist(), multiplier=float(critical[i]), located=True, symmetric=False)
        for i in np.flatnonzero((kind == "jump_down") | (kind == "jump_up"))
    ]
    size = np.abs(critical) - 1
    for i in np.flatnonzero((size[:-1] * size[1:] < 0) & (kind[:-1] == "") & (kind[1:] == "")):
        h = int(max(H[i], H[i + 1]))
        try:
            w, x, mu = multiharmonic.critical_crossing(replace(p, harmonics=h), X[i : i + 2, : 2 * h], omega[i : i + 2])
            located = True
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            j = i if abs(size[i]) < abs(size[i + 1]) else i + 1
            w, x, mu, located = omega[j], X[j, : 2 * h], critical[j], False
        out.append(
            dict(
                amplitude_Nm=float(amplitude_Nm),
                kind="symmetry_breaking" if np.real(mu) > 0 else "period_doubling",
                freq_Hz=float(w / (2 * np.pi)),
                harmonics=h,
                coefficients=np.asarray(x).tolist(),
                multiplier=float(np.real(mu)),
                located=located,
                symmetric=False,
            )
        )
    return out


def build(params, results):
    (orbits,) = stage.read_inputs(results, *READS)
    exp = params.experiment
    omega_range = (2 * np.pi * exp.sweep_freq_min_Hz, 2 * np.pi * exp.sweep_freq_max_Hz)
    points = {k: [] for k in POINT_COLUMNS}
    ranges = {k: [] for k in RANGE_COLUMNS}
    found = []
    by_amplitude = {}
    for r in orbits["bifurcation_points"]:
        if r["kind"] == "symmetry_breaking" and r["located"]:
            by_amplitude.setdefault(r["amplitude_Nm"], []).append(r)
    for a, records in sorted(by_amplitude.items()):
        starts = [_point(params, r) for r in records]
        reached = set()
        k = 0
        for i, start in enumerate(starts):
            if i in reached:
                continue
            others = [j for j in range(len(starts)) if j != i]
            row = dict(amplitude_Nm=a, family=k, born_Hz=start[2] / (2 * np.pi), ends_Hz=np.nan, end="", from_Hz=np.nan, to_Hz=np.nan, stable_from_Hz=np.nan, stable_to_Hz=np.nan, rejoin_gap_Hz=np.nan, status="found", note="")
            try:
                fam = asymmetric.family(*start, omega_range, params.nsee.peak_deflection, [starts[j] for j in others])
            except (RuntimeError, ValueError, np.linalg.LinAlgError) as err:
                row.update(status="not_started", note=str(err))
            else:
                if fam["partner"] is not None:
                    reached.add(others[fam["partner"]])
                columns = _columns(fam)
                f, stable = columns["freq_Hz"], columns["stable"] == "true"
                row.update(ends_Hz=f[-1], end=fam["end"], from_Hz=f.min(), to_Hz=f.max(), rejoin_gap_Hz=fam["rejoin_gap"] / (2 * np.pi))
                if stable.any():
                    row.update(stable_from_Hz=f[stable].min(), stable_to_Hz=f[stable].max())
                n = f.size
                for key, v in dict(amplitude_Nm=np.full(n, a), family=np.full(n, k), **columns).items():
                    points[key] += list(v)
                found += bifurcation_points(fam, columns, a)
            for key in RANGE_COLUMNS:
                ranges[key].append(row[key])
            k += 1
    return {
        "asymmetric.csv": stage.csv_text({k: np.array(v) for k, v in points.items()}),
        "asymmetric_ranges.csv": stage.csv_text({k: np.array(v) for k, v in ranges.items()}),
        "asymmetric_orbits.json": json.dumps(dict(bifurcation_points=found), indent=1) + "\n",
    }


if __name__ == "__main__":
    stage.main(build)
