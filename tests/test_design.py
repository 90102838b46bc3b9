"""Beyond the paper: design chart, inverse design and the LPV export (issue 8)."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

from pipeline.build.stage import read_csv
from pipeline.model import describing_function
from pipeline.model.describing_function import amplitude_from_torque, df_stiffness
from pipeline.model.linear_sea_relations import transfer_function
from pipeline.model.params import load
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers import first_harmonic
from pipeline.solvers.simulate import simulate
from pipeline.solvers.stepped_sweep import start_state
from pipeline.tools import inverse_design

control = pytest.importorskip("control")


def test_the_docs_load_lpv_json_into_python_control(reference, paper, monkeypatch):
    # the two lines of docs/beyond.md, run as written, from the build's folder
    code = re.search(r"```python\n(.*?)```", (REPO / "docs" / "beyond.md").read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) == 2
    monkeypatch.chdir(reference)
    scope = {}
    exec(code, scope)
    G = scope["G"]
    doc = json.loads((reference / "results" / "lpv.json").read_text())
    J, D = paper.actuator.J_act, paper.actuator.D_act
    assert len(G) == len(doc["points"]) >= 8
    for g, p in zip(G, doc["points"]):
        N = p["N_Nm_per_rad"]
        # eq. (lpv): unit DC gain, poles of J s^2 + D s + N, the SEA transfer function
        assert control.dcgain(g) == pytest.approx(1.0, rel=1e-12)
        np.testing.assert_allclose(np.sort_complex(g.poles()), np.sort_complex(np.roots([J, D, N])), rtol=1e-10)
        w = 2 * np.pi * 9.0
        assert complex(g(1j * w)) == pytest.approx(complex(transfer_function(1j * w, J, D, N)), rel=1e-12)


def test_lpv_grid_covers_the_params_amplitudes_and_schedules_by_eq_nr(reference, paper):
    doc = json.loads((reference / "results" / "lpv.json").read_text())
    A = [p["A_rad"] for p in doc["points"]]
    amps = np.array(paper.experiment.torque_amplitudes_Nm)
    own = amplitude_from_torque(paper.nsee.law(PAPER_DF[1]), amps)
    assert min(A) <= own.min() and max(A) >= own.max()
    for a in own:
        assert np.min(np.abs(np.array(A) - a)) == 0.0  # each amplitude's own A is a grid point
    s = doc["schedule"]
    np.testing.assert_allclose(
        s["A_rad"], amplitude_from_torque(paper.nsee.law(PAPER_DF[1]), np.array(s["amplitude_Nm"])), rtol=1e-15
    )
    np.testing.assert_allclose(s["params_N_Nm_per_rad"], df_stiffness(paper.nsee, amps, *PAPER_DF), rtol=1e-15)


def test_design_chart_agrees_with_the_operating_points(reference):
    c = {
        k: np.array(v, dtype=float)
        for k, v in read_csv(reference / "results" / "design_chart.csv").items()
        if not k.endswith("_status")
    }
    op = {k: np.array(v, dtype=float) for k, v in read_csv(reference / "results" / "operating_points.csv").items()}
    # at the largest amplitude the secant is the linear spring of eq. (kdes), and
    # every model's frequency is the operating point's
    assert c["secant_sat_freq_Hz"][-1] == pytest.approx(c["linear_spring_sat_freq_Hz"][-1], rel=1e-14)
    for col, op_col in (
        ("df_paper_sat_freq_Hz", "df_maclaurin_sat_freq_Hz"),
        ("df_exact_sat_freq_Hz", "df_exact_sat_freq_Hz"),
        ("secant_sat_freq_Hz", "secant_sat_freq_Hz"),
    ):
        assert c[col][-1] == pytest.approx(op[op_col][-1], rel=1e-12)
    assert np.all(np.diff(c["secant_sat_freq_Hz"]) > 0)  # the NSEE stiffens with torque


def test_bandwidth_csv_matches_the_folds(reference):
    bw = read_csv(reference / "results" / "bandwidth.csv")
    folds = read_csv(reference / "results" / "folds.csv")
    for a, m, g, b in zip(bw["amplitude_Nm"], bw["method"], bw["guaranteed_Hz"], bw["best_case_Hz"]):
        assert float(g) < float(b)
        row = [i for i, (fa, fm) in enumerate(zip(folds["amplitude_Nm"], folds["method"])) if fa == a and fm == m][0]
        # hardening: the bandwidth band is the hysteresis band, to the 0.01 Hz grid
        assert float(b) == pytest.approx(float(folds["jump_down_Hz"][row]), abs=0.011)
        assert float(g) == pytest.approx(float(folds["jump_up_Hz"][row]), abs=0.011)


# -- inverse design (pipeline.tools.inverse_design) ----------------------------------------


def test_design_cli_documents_itself():
    out = subprocess.run(
        [sys.executable, "-m", "pipeline.tools.inverse_design", "--help"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for flag in ("--torque", "--target", "--max-deflection-rad", "--n", "--k-s", "--R", "--r", "--catalogue", "--out"):
        assert flag in out


def test_bad_design_input_is_one_line_and_status_2(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline.tools.inverse_design",
            str(REPO / "params" / "paper.toml"),
            "--torque",
            "15:1",
            "--target",
            "15:15",
            "--max-deflection-rad",
            "0.5",
            "--out",
            str(tmp_path / "d.toml"),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "--torque = '15:1'" in proc.stderr
    assert not (tmp_path / "d.toml").exists()


def test_a_design_for_the_papers_target_holds_in_simulation(tmp_path):
    # the paper's target, more than 15 Hz at +-15 N m, as a guaranteed steady-state
    # bandwidth; the design comes back as a params file and is checked in time
    out = tmp_path / "design.toml"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline.tools.inverse_design",
            str(REPO / "params" / "paper.toml"),
            "--torque",
            "1:15",
            "--target",
            "15:15",
            "--max-deflection-rad",
            "1.0",
            "--n",
            "4:4",
            "--k-s",
            "5:60",
            "--R",
            "60:80",
            "--r",
            "30:50",
            "--grid",
            "2",
            "--starts",
            "1",
            "--out",
            str(out),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    )
    p = load(out)  # a params file as it is
    assert p.nsee.n_springs == 4 and 60e-3 <= p.nsee.R <= 80e-3 and 30e-3 <= p.nsee.r <= 50e-3
    J, D = p.actuator.J_act, p.actuator.D_act
    guaranteed, _ = first_harmonic.bandwidths(describing_function.df_law(p.nsee, "exact"), J, D, 15.0)
    assert 15.0 <= guaranteed / (2 * np.pi) < 15.01  # the smallest K that meets it
    # in time, from rest and from both branches' states: every steady state at
    # 14.8 Hz transmits more than the input; at 15.2 Hz the non-resonant one does not
    cases = [(f, how) for f in (14.8, 15.2) for how in ("rest", "up", "down")]
    starts = [(0.0, 0.0) if how == "rest" else start_state(p, 15.0, f, how)[:2] for f, how in cases]
    res = simulate(
        p.nsee,
        p.actuator,
        np.full(6, 15.0),
        2 * np.pi * np.array([f for f, _ in cases]),
        None,
        1e-6,
        10.0,
        physical=True,
        initial_state=tuple(np.array(starts).T),
    )
    gains = dict(zip(cases, 20 * np.log10(res.gain_steady)))
    assert res.settled.all()
    assert all(gains[14.8, how] > 0 for how in ("rest", "up", "down"))
    assert gains[15.2, "down"] < 0


def test_catalogue_rates_are_used_as_they_are():
    req = inverse_design.Requirements(
        1.0, 15.0, ((15.0, 12.0),), 0.5, (4, 4), (1e3, 1e5), (0.07, 0.07), (0.04, 0.04), catalogue=(8e3, 16e3, 32e3)
    )
    found = inverse_design.search(req, 0.005, 0.1, grid=2, keep=1)
    assert found and all(d.k_s in req.catalogue for d in found)


def test_design_chart_zero_db_is_the_static_df_models_crossing(reference):
    # the 0 dB crossing of eq. (3) at N_tau(A) is where the paper's static-A DF model's
    # steady-state gain (simulated, finest grid) crosses 0 dB, to the grid's interpolation
    from pipeline.model.result_names import PAPER_DF
    from pipeline.solvers.crossings import zero_crossing_frequency

    c = read_csv(reference / "results" / "design_chart.csv")
    d = read_csv(reference / "results" / "fa_dfs.csv")
    step = min(float(x) for x in d["grid_step_Hz"])
    rows = [
        i
        for i in range(len(d["freq_Hz"]))
        if float(d["grid_step_Hz"][i]) == step
        and float(d["amplitude_Nm"][i]) == float(c["amplitude_Nm"][-1])
        and (d["stiffness"][i], d["inversion"][i]) == PAPER_DF
    ]
    f = np.array([float(d["freq_Hz"][i]) for i in rows])
    g = np.array([float(d["gain_steady_dB"][i]) for i in rows])
    order = np.argsort(f)
    assert zero_crossing_frequency(f[order], g[order], "interpolated") == pytest.approx(
        float(c["df_paper_zero_db_Hz"][-1]), abs=0.02
    )


def test_a_drives_speed_limit_makes_the_design_stiffer_and_holds_in_time():
    # one bar pair: without a drive the smallest K meets the bandwidth; a drive too slow for the
    # steady state it gives at the target needs a stiffer element, and the smallest K that meets both
    # is found; in time, the drive's speed over the settled cycle is then near its limit, not above it
    from scipy.integrate import solve_ivp

    from pipeline.model.elastic_element import NSEE
    from pipeline.model.motor import Motor

    J, D, a, f = 0.005, 0.1, 9.0, 12.0
    bars = dict(n=(4, 4), k_s=(1e3, 1e5), R=(0.07, 0.07), r=(0.04, 0.04))
    free = inverse_design.Requirements(1.0, a, ((a, f),), 1.0, **bars)
    K_free = inverse_design.smallest_scale(0.07, 0.04, free, J, D, "exact")
    law = describing_function.df_law(NSEE(1, K_free, 0.07, 0.04), "exact")
    A, _ = first_harmonic.point_at_frequency(law, J, D, a, 2 * np.pi * f)
    v_max = 0.8 * 2 * np.pi * f * A  # 80 % of the speed that design needs
    slow = inverse_design.Requirements(
        1.0, a, ((a, f),), 1.0, **bars, motor=Motor(peak_torque=12.0, continuous_torque=8.0, max_speed=v_max)
    )
    K = inverse_design.smallest_scale(0.07, 0.04, slow, J, D, "exact")
    assert K > K_free * 1.01
    nsee = NSEE(1, K, 0.07, 0.04)
    w = 2 * np.pi * f

    def rhs(t, y):
        return [y[1], (a * np.sin(w * t) - D * y[1] - float(nsee.torque(np.array([y[0]]))[0])) / J]

    T = 1 / f
    t = 39 * T + T * np.arange(2048) / 2048
    sol = solve_ivp(rhs, (0, 40 * T), [0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t)
    peak = np.max(np.abs(sol.y[1]))
    # the DF balance's first harmonic against the exact model's cycle: the limit holds in time, and
    # binds (the DF balance overstates this large orbit's speed, so its check errs on the safe side)
    assert 0.85 * v_max <= peak <= v_max
