"""An orbit family off the primary branch, as table columns and bifurcation records.

Beyond the paper. The asymmetric families (pipeline.solvers.branch_switching) and
the subharmonic ones (pipeline.solvers.subharmonic_orbits, and the 1:2 families born at
period doublings) come out of the continuation as one dict, ``fam``:
``problem`` (the balance at the family's largest H), ``coefficients``
(n, 2 H_max) [rad], ``omega`` (the base frequency, omega_input / nu)
[rad/s], ``harmonics`` and ``point`` ("jump_down"/"jump_up" at a fold,
"symmetry_breaking"/"period_doubling" at a family's ends on the orbits it
branched off, "" elsewhere) per point. Here they become the columns every
family table shares, each point checked at its own truncation, and the
records of their folds and multiplier crossings for the shooting check
(pipeline.stages.bifurcations).
"""

from dataclasses import replace

import numpy as np

from pipeline.model.describing_function import amplitude_from_torque
from pipeline.solvers import floquet, harmonic_balance, orbit_measures

FOLDS = ("jump_down", "jump_up")
ENDS = ("symmetry_breaking", "period_doubling")  # a family's points on the orbits it branched off


def from_record(params, record):
    """(Problem, x, base omega) of a bifurcation record (floquet.bifurcation_records) of ``params``' actuator."""
    nsee, a, nu = params.nsee, record["amplitude_Nm"], record.get("nu", 1)
    x_ref = float(amplitude_from_torque(nsee.law("exact"), a))
    omega_ref = 2 * np.pi * params.experiment.sweep_freq_max_Hz / nu
    problem = harmonic_balance.Problem(
        nsee,
        params.actuator.J_act,
        params.actuator.D_act,
        a,
        record["harmonics"],
        x_ref,
        omega_ref,
        forcing_order=nu,
        symmetric=record.get("symmetric", True),
    )
    return problem, np.array(record["coefficients"]), 2 * np.pi * record["freq_Hz"] / nu


def capped_note(cap):
    """The ``note`` of a bifurcation point whose family the params' cap left uncontinued."""
    return f"not continued: continuation.max_families_per_amplitude = {cap} was reached at this amplitude"


def mean_deflection(X):
    """The orbit's mean deflection a_0 [rad] (its asymmetry), per row of a balance over every order."""
    return np.atleast_2d(X)[:, 0]


def input_freq_hz(fam):
    """The input frequency [Hz] of each point: nu times the base."""
    return fam["problem"].forcing_order * fam["omega"] / (2 * np.pi)


def columns(fam):
    """The per-point columns of one family.

    Returns
    -------
    dict
        freq_Hz (the input frequency, nu times the base), gain_dB (RMS over
        the orbit, Sec. IV), deflection_rad (max |theta|), mean_rad (a_0;
        zero for a half-wave symmetric orbit), stable ("true" where every
        Floquet multiplier over the base period lies inside the unit
        circle, and at the family's marked points, which bound its stable
        runs as a fold does), point, harmonics, critical_multiplier (real
        part), residual and omitted (over A_tau, at the point's own H),
        status ("ok", "truncated", "residual").
    """
    p, X, omega = fam["problem"], fam["coefficients"], fam["omega"]
    mu = floquet.floquet_multipliers(p, X, omega)
    critical = mu[np.arange(mu.shape[0]), np.argmax(np.abs(mu), axis=1)].real
    H = fam["harmonics"]
    residual = (
        np.array(
            [
                np.linalg.norm(harmonic_balance.residual(replace(p, harmonics=int(h)), x[: 2 * h], w)[0])
                for h, x, w in zip(H, X, omega)
            ]
        )
        / p.A_tau
    )
    omitted = np.empty(omega.size)
    for h in np.unique(H):  # the points of one truncation at once
        omitted[H == h] = harmonic_balance.omitted_harmonics(replace(p, harmonics=int(h)), X[H == h, : 2 * h])
    gain, deflection, _ = orbit_measures.orbit_measures(p, X, stiffness=False)
    return dict(
        freq_Hz=input_freq_hz(fam),
        gain_dB=20 * np.log10(gain),
        deflection_rad=deflection,
        mean_rad=np.zeros(omega.size) if p.symmetric else mean_deflection(X),
        stable=np.where((np.abs(critical) < 1) | (fam["point"] != ""), "true", "false"),
        point=fam["point"],
        harmonics=fam["harmonics"],
        critical_multiplier=critical,
        residual=residual,
        omitted=omitted,
        status=harmonic_balance.point_status(residual, omitted),
    )


def records(fam, cols, **fields):
    """The family's folds and multiplier crossings between its ends (floquet.bifurcation_records).

    Its ends on the orbits it branched off are left out: they are those
    orbits' bifurcation points (recorded with them), with a multiplier of
    +1, and no crossing is sought between an end and its neighbour.
    """
    inner = ~np.isin(fam["point"], ENDS)
    folds = np.where(np.isin(fam["point"], FOLDS), fam["point"], "")[inner]
    X, omega, H = fam["coefficients"][inner], fam["omega"][inner], fam["harmonics"][inner]
    return floquet.bifurcation_records(
        fam["problem"],
        X,
        omega,
        H,
        folds,
        np.zeros(folds.size, dtype=int),
        cols["critical_multiplier"][inner],
        **fields,
    )


def stable_runs(freq_hz, stable):
    """(lowest, highest) frequency [Hz] of each run of consecutive stable points along a family.

    A lone stable point (a fold or a family's end, marked stable, between
    unstable ones) bounds runs rather than making one.
    """
    edges = np.flatnonzero(np.diff(np.concatenate([[0], stable.astype(int), [0]])))
    return [
        (float(freq_hz[i:j].min()), float(freq_hz[i:j].max())) for i, j in zip(edges[0::2], edges[1::2]) if j - i >= 2
    ]


class Tables:
    """A stage's family outputs, built family by family: a points table, a ranges table and the bifurcation records.

    Parameters
    ----------
    point_columns, range_columns : tuple of str
        The two tables' columns.
    defaults : dict
        The range row's fields before a family fills them (NaN, "", 0).
    """

    def __init__(self, point_columns, range_columns, defaults):
        self.point_columns, self.range_columns, self.defaults = point_columns, range_columns, defaults
        self.points = {k: [] for k in point_columns}
        self.ranges = {k: [] for k in range_columns}
        self.records = []
        self.count = {}

    def add(self, keys, row, fam=None):
        """One family's range row, and its points and records where it was found (``fam``); returns the row.

        Parameters
        ----------
        keys : dict
            The columns that name the family's group (amplitude_Nm, nu):
            ``family`` numbers the families within it, in the order added.
        row : dict
            The range row's fields the caller knows.
        fam : dict, optional
            The family (the module docstring's ``fam``).

        Returns
        -------
        dict
            The range row, with the family's range and stable range.
        """
        group = tuple(keys.values())
        k = self.count.get(group, 0)
        self.count[group] = k + 1
        row = {**self.defaults, **keys, "family": k, **row}
        if fam is not None:
            cols = {key: v for key, v in columns(fam).items() if key in self.point_columns}
            f, stable = cols["freq_Hz"], cols["stable"] == "true"
            row.update(from_Hz=f.min(), to_Hz=f.max(), stable_runs=len(stable_runs(f, stable)))
            if stable.any():
                row.update(stable_from_Hz=f[stable].min(), stable_to_Hz=f[stable].max())
            n = f.size
            for key, v in dict(
                {name: np.full(n, value) for name, value in keys.items()}, family=np.full(n, k), **cols
            ).items():
                self.points[key] += list(v)
            self.records += records(fam, cols, family=k)
        for key in self.range_columns:
            self.ranges[key].append(row[key])
        return row

    def contents(self, points_name, ranges_name, records_name, amplitudes_Nm):
        """{file name: content}: the two tables as columns, and the records with the amplitudes searched.

        A stage writes them with pipeline.build.stage.file_texts.
        """
        return {
            points_name: {k: np.array(v) for k, v in self.points.items()},
            ranges_name: {k: np.array(v) for k, v in self.ranges.items()},
            records_name: dict(amplitudes_Nm=list(map(float, amplitudes_Nm)), bifurcation_points=self.records),
        }
