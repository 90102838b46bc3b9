"""Beyond the paper: the LPV export and the design chart (issue 8, first part)."""

import json
import re

import numpy as np
import pytest

from conftest import REPO
from pipeline.describing import PAPER_DF, amplitude_from_torque, df_stiffness
from pipeline.linear_sea import transfer_function
from pipeline.stage import read_csv

control = pytest.importorskip("control")


def test_readme_loads_lpv_json_into_python_control(reference, paper, monkeypatch):
    # the two lines of the README, run as written, from the build's folder
    code = re.search(r"```python\n(.*?)```", (REPO / "README.md").read_text(), re.S).group(1)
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
    np.testing.assert_allclose(s["A_rad"], amplitude_from_torque(paper.nsee.law(PAPER_DF[1]), np.array(s["amplitude_Nm"])), rtol=1e-15)
    np.testing.assert_allclose(s["params_N_Nm_per_rad"], df_stiffness(paper.nsee, amps, *PAPER_DF), rtol=1e-15)


def test_design_chart_agrees_with_the_operating_points(reference):
    c = {k: np.array(v, dtype=float) for k, v in read_csv(reference / "results" / "design_chart.csv").items()}
    op = {k: np.array(v, dtype=float) for k, v in read_csv(reference / "results" / "operating_points.csv").items()}
    # at the largest amplitude the secant is the linear spring of eq. (kdes), and
    # every model's frequency is the operating point's
    assert c["secant_sat_freq_Hz"][-1] == pytest.approx(c["linear_spring_sat_freq_Hz"][-1], rel=1e-14)
    for col, op_col in (("df_paper_sat_freq_Hz", "df_maclaurin_sat_freq_Hz"), ("df_exact_sat_freq_Hz", "df_exact_sat_freq_Hz"), ("secant_sat_freq_Hz", "secant_sat_freq_Hz")):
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
