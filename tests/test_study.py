"""Studies over many actuators (issue 35): the study file, a row against make all, Dask, faults, resume, time limit.

The Dask tests share one embedded cluster (the study's own: TLS on
127.0.0.1, two single-threaded workers) and a cheap study: the paper's
actuator at +-3 N m over 1-20 Hz, its spring rate on a grid.
"""

import csv
import json
import os
import signal
import textwrap
import time
from pathlib import Path

import legibility
import numpy as np
import pandas as pd
import pytest
from conftest import PAPER_TOML
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import binomtest

from pipeline.tools import study, study_actuator, study_file, study_report

CHEAP = """\
[study]
base = "{base}"
kind = "grid"
time_limit_s = 120

[set.experiment]
torque_amplitudes_Nm = [3]
sweep_freq_max_Hz = 20
sweep_freq_steps_Hz = [1]
trace_cases_Nm_Hz = [[3, 4]]

[vary.nsee]
k_s_N_per_mm = {{ low = 28, high = 36, points = {points} }}
"""


def write_study(folder, text, name="s.toml"):
    path = Path(folder) / name
    path.write_text(textwrap.dedent(text).format(base=PAPER_TOML))
    return path


def journal(out):
    with open(Path(out) / study.JOURNAL, newline="") as f:
        return list(csv.DictReader(f))


NUMBA_BEFORE = os.environ.get("NUMBA_NUM_THREADS")  # as the test process had it before any cluster


@pytest.fixture(scope="module")
def client():
    c, cluster = study._client(None, 2)
    yield c
    c.close()
    cluster.close()


# -- the study file ------------------------------------------------------------------------------------------------

BAD = {
    "study.kind": (
        '[study]\nbase = "{base}"\nkind = "random"\n[vary.nsee]\nR_mm = {{ low = 60, high = 80 }}\n',
        "study.kind",
    ),
    "samples": (
        '[study]\nbase = "{base}"\nkind = "tolerance"\nseed = 1\n[vary.nsee]\nR_mm = {{ dist = "normal", sd = 1 }}\n',
        "study.samples",
    ),
    "dist": (
        '[study]\nbase = "{base}"\nkind = "tolerance"\nsamples = 3\nseed = 1\n[vary.nsee]\nR_mm = {{ dist = "cauchy", sd = 1 }}\n',
        "vary.nsee.R_mm.dist",
    ),
    "sd": (
        '[study]\nbase = "{base}"\nkind = "tolerance"\nsamples = 3\nseed = 1\n[vary.nsee]\nR_mm = {{ dist = "normal", sd = -1 }}\n',
        "vary.nsee.R_mm.sd",
    ),
    "unknown key": (
        '[study]\nbase = "{base}"\nkind = "grid"\n[vary.nsee]\nR_mm = {{ low = 60, high = 80, points = 3, step = 1 }}\n',
        "vary.nsee.R_mm.step",
    ),
    "not a number": (
        '[study]\nbase = "{base}"\nkind = "grid"\n[vary.experiment]\ntorque_amplitudes_Nm = {{ low = 1, high = 2, points = 2 }}\n',
        "vary.experiment.torque_amplitudes_Nm",
    ),
    "points": (
        '[study]\nbase = "{base}"\nkind = "grid"\n[vary.nsee]\nR_mm = {{ low = 60, high = 80, points = 0 }}\n',
        "vary.nsee.R_mm.points",
    ),
    "target": (
        '[study]\nbase = "{base}"\nkind = "grid"\ntarget_amplitude_Nm = 4\ntarget_freq_Hz = 15\n[vary.nsee]\nR_mm = {{ low = 60, high = 80, points = 2 }}\n',
        "study.target_amplitude_Nm",
    ),
    "base file": (
        '[study]\nbase = "{base}"\nkind = "grid"\n[set.nsee]\nR_mm = -70\n[vary.nsee]\nr_mm = {{ low = 30, high = 40, points = 2 }}\n',
        "nsee.R_mm",
    ),
    "no base": (
        '[study]\nbase = "nowhere.toml"\nkind = "grid"\n[vary.nsee]\nR_mm = {{ low = 60, high = 80, points = 2 }}\n',
        "study.base",
    ),
    "a count with no whole number": (
        '[study]\nbase = "{base}"\nkind = "latin_hypercube"\nsamples = 3\nseed = 1\n[vary.nsee]\nn_springs = {{ low = 2.2, high = 2.8 }}\n',
        "vary.nsee.n_springs",
    ),
    "more grid points than whole numbers": (
        '[study]\nbase = "{base}"\nkind = "grid"\n[vary.nsee]\nn_springs = {{ low = 2, high = 4, points = 5 }}\n',
        "vary.nsee.n_springs.points",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_study_file_is_one_line_naming_the_key_exit_2_and_nothing_written(case, tmp_path, capsys):
    text, key = BAD[case]
    path = write_study(tmp_path, text)
    out = tmp_path / "out"
    assert study.main([str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err, err
    assert not out.exists()


def test_draws_follow_their_laws_and_the_file_alone(tmp_path):
    path = write_study(
        tmp_path,
        """\
        [study]
        base = "{base}"
        kind = "tolerance"
        samples = 4000
        seed = 7
        [vary.nsee]
        k_s_N_per_mm = {{ dist = "normal", rel_sd = 0.025 }}
        R_mm = {{ dist = "uniform", half_width = 0.2 }}
        n_springs = {{ dist = "uniform", low = 2, high = 6 }}
        """,
    )
    s = study_file.load(path)
    again = study_file.load(path)
    assert np.array_equal(s.values, again.values)
    assert s.values.shape == (4001, 3) and list(s.values[0]) == [32.0, 70.0, 4.0]
    k, R, n = s.values[1:].T
    # normal: mean 32, sd 0.8, to 4 standard errors
    assert abs(k.mean() - 32) < 4 * 0.8 / np.sqrt(k.size) and abs(k.std() - 0.8) < 4 * 0.8 / np.sqrt(2 * k.size)
    assert R.min() >= 69.8 and R.max() <= 70.2 and abs(R.mean() - 70) < 4 * 0.4 / np.sqrt(12 * R.size)
    assert set(np.unique(n)) == {2.0, 3.0, 4.0, 5.0, 6.0}  # a count is a whole number
    assert "n_springs = 5\n" in s.params_text(int(np.flatnonzero(n == 5)[0]) + 1)


def test_a_count_is_drawn_from_the_whole_numbers_inside_its_range(tmp_path):
    # n_springs = 4 +- 10 %: [3.6, 4.4] holds 4 alone; [1.5, 4.5] holds 2, 3, 4, each as likely
    s = study_file.load(
        write_study(
            tmp_path,
            '[study]\nbase = "{base}"\nkind = "tolerance"\nsamples = 300\nseed = 3\n[set.nsee]\nn_springs = 4\n'
            '[vary.nsee]\nn_springs = {{ dist = "uniform", rel_half_width = 0.1 }}\n',
        )
    )
    assert set(s.values[:, 0]) == {4.0}
    s = study_file.load(
        write_study(
            tmp_path,
            '[study]\nbase = "{base}"\nkind = "latin_hypercube"\nsamples = 300\nseed = 3\n'
            "[vary.nsee]\nn_springs = {{ low = 1.5, high = 4.5 }}\n",
        )
    )
    values, counts = np.unique(s.values[1:, 0], return_counts=True)
    assert values.tolist() == [2.0, 3.0, 4.0] and counts.tolist() == [100, 100, 100]


def test_a_grid_is_every_combination_and_a_latin_hypercube_one_sample_per_stratum(tmp_path):
    grid = study_file.load(
        write_study(
            tmp_path,
            '[study]\nbase = "{base}"\nkind = "grid"\n[vary.nsee]\nR_mm = {{ low = 60, high = 80, points = 3 }}\n'
            "r_mm = {{ low = 30, high = 40, points = 2 }}\n",
        )
    )
    assert {tuple(v) for v in grid.values[1:]} == {(R, r) for R in (60, 70, 80) for r in (30, 40)}
    lhs = study_file.load(
        write_study(
            tmp_path,
            '[study]\nbase = "{base}"\nkind = "latin_hypercube"\nsamples = 50\nseed = 3\n[vary.nsee]\n'
            "R_mm = {{ low = 60, high = 80 }}\nr_mm = {{ low = 30, high = 40 }}\n",
        )
    )
    for j, (lo, hi) in enumerate(((60, 80), (30, 40))):
        strata = np.floor((lhs.values[1:, j] - lo) / (hi - lo) * 50).astype(int)
        assert sorted(strata) == list(range(50))


# -- one actuator -----------------------------------------------------------------------------------------------------


def _cells(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _row_cells(row):
    """The row as the study's table prints it."""
    return dict(zip(row, next(csv.reader([study.row_line(list(row), row)]))))


def _check_against_build(row, results):
    """Every headline figure of ``row`` equals, as printed, the build's bandwidth, folds, fold curves and datasheet."""
    cells = _row_cells(row)
    checked = 0
    for r in _cells(results / "bandwidth.csv"):
        s = study_actuator.suffix(float(r["amplitude_Nm"]))
        if f"guaranteed_Hz_{r['method']}_{s}" not in cells:
            continue
        for q in ("guaranteed_Hz", "guaranteed_status", "best_case_Hz", "best_case_status"):
            assert cells[f"{q}_{r['method']}_{s}"] == r[q], (q, r)
        if r["method"] == "multiharmonic":
            assert (cells[f"every_family_Hz_{s}"], cells[f"every_family_status_{s}"]) == (
                r["every_family_Hz"],
                r["every_family_status"],
            )
        checked += 1
    for r in _cells(results / "folds.csv"):
        s = study_actuator.suffix(float(r["amplitude_Nm"]))
        if f"jump_up_Hz_{r['method']}_{s}" in cells:
            for q in ("jump_up_Hz", "jump_up_status", "jump_down_Hz", "jump_down_status"):
                assert cells[f"{q}_{r['method']}_{s}"] == r[q], (q, r)
            checked += 1
    for r in _cells(results / "datasheet.csv"):
        s = study_actuator.suffix(float(r["amplitude_Nm"]))
        if f"drive_{s}" in cells:
            for q in ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W", "drive"):
                assert cells[f"{q}_{s}"] == r[q], (q, r)
            assert cells[f"needs_status_{s}"] == r["status"]
            checked += 1
    curves = _cells(results / "fold_curves.csv")
    for m in ("df_maclaurin", "df_exact", "multiharmonic"):
        cusps = [float(r["amplitude_Nm"]) for r in curves if r["method"] == m and r["kind"] == "cusp"]
        assert cells[f"cusp_Nm_{m}"] == (repr(min(cusps)) if cusps else "nan")
    return checked


def test_a_row_equals_the_make_all_results_of_its_actuator(reference, small, tmp_path):
    """The paper's actuator, studied at +-15 N m only ([set]), and the small build's actuator, as a whole."""
    paper = study_file.load(
        write_study(
            tmp_path,
            '[study]\nbase = "{base}"\nkind = "grid"\n[set.experiment]\ntorque_amplitudes_Nm = [15]\n'
            "[vary.nsee]\nR_mm = {{ low = 70, high = 70, points = 1 }}\n",
        )
    )
    row = study_actuator.evaluate(0, paper.params_text(0), 300)
    assert row["status"] == "ok", row
    assert _check_against_build(row, Path(reference) / "results") == 3 + 3 + 1
    params_path, out = small
    row = study_actuator.evaluate(0, Path(params_path).read_text(), 300)
    assert row["status"] == "ok", row
    assert _check_against_build(row, Path(out) / "results") == 2 * (3 + 3 + 1)


def test_a_rejected_or_over_budget_draw_is_a_row_with_the_loaders_message():
    text = PAPER_TOML.read_text().replace("k_s_N_per_mm = 32", "k_s_N_per_mm = -1.5")
    row = study_actuator.evaluate(4, text, 60)
    assert row["status"] == "rejected" and "nsee.k_s_N_per_mm = -1.5" in row["error"]
    text = PAPER_TOML.read_text().replace("settle_max_time_s = 5", "settle_max_time_s = 100000")
    row = study_actuator.evaluate(5, text, 60)
    assert row["status"] == "rejected" and "experiment.settle_max_time_s" in row["error"] and "budget" in row["error"]


def test_make_study_runs_a_study_whose_every_draw_is_refused_to_its_report(tmp_path):
    """The make target end to end; a study with nothing computed still reports, in words."""
    from conftest import make

    path = write_study(
        tmp_path,
        CHEAP.split("[vary.nsee]")[0].replace('kind = "grid"', 'kind = "tolerance"\nsamples = 3\nseed = 1')
        + '[vary.nsee]\nk_s_N_per_mm = {{ dist = "normal", mean = -5, sd = 1 }}\n',
    )
    # the nominal (actuator 0) is the base's own 32 N/mm: it alone is computed
    out = tmp_path / "out"
    result = make("study", f"STUDY={path}", f"STUDY_OUT={out}", "WORKERS=1")
    assert f"wrote {out / 'study.csv'}" in result.stdout
    rows = journal(out)
    assert sorted(r["status"] for r in rows) == ["ok", "rejected", "rejected", "rejected"]
    md = (out / "study.md").read_text()
    assert "3 actuators drawn (tolerance) about the base design (actuator 0): 0 ok, 3 rejected" in md
    assert "| 3 | 0 of 0 | - | - | - | no target |" in md


def test_two_threads_of_one_worker_each_get_their_own_actuators_row(tmp_path):
    # a lab's worker may run several tasks at once: each thread has its own sandbox, so no reply goes astray
    from concurrent.futures import ThreadPoolExecutor

    s = study_file.load(write_study(tmp_path, CHEAP.replace("{points}", "2")))
    with ThreadPoolExecutor(2) as pool:
        rows = list(pool.map(lambda i: study_actuator.evaluate(i, s.params_text(i), 120), (1, 2)))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    # the softer spring (actuator 1) has the lower bandwidth
    g = [r["guaranteed_Hz_multiharmonic_3Nm"] for r in rows]
    assert g[0] < g[1]


def test_the_time_limit_stops_an_actuator_and_the_next_one_runs(tmp_path):
    s = study_file.load(write_study(tmp_path, CHEAP.replace("{points}", "1")))
    started = time.monotonic()
    row = study_actuator.evaluate(0, s.params_text(0), 0.3)
    assert row["status"] == "time_limit" and time.monotonic() - started < 2.0
    row = study_actuator.evaluate(0, s.params_text(0), 120)
    assert row["status"] == "ok" and row["guaranteed_status_multiharmonic_3Nm"] == "found"


# -- many actuators on Dask -------------------------------------------------------------------------------------------


def test_a_study_runs_on_the_embedded_cluster_and_a_rerun_computes_nothing(tmp_path, capsys):
    path = write_study(tmp_path, CHEAP.replace("{points}", "2"))
    out = tmp_path / "out"
    assert study.main([str(path), "--out", str(out), "--workers", "2"]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 1 and printed[0].startswith(f"wrote {out / 'study.csv'}") and "3 computed now" in printed[0]
    rows = journal(out)
    assert sorted(int(r["actuator"]) for r in rows) == [0, 1, 2]
    assert all(r["status"] == "ok" for r in rows)
    table = (out / "study.csv").read_text()
    lines = table.splitlines()
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2"] and "seconds" not in lines[0]
    # a stiffer spring, a higher bandwidth: the grid's rows are its own actuators
    g = [float(r["guaranteed_Hz_multiharmonic_3Nm"]) for r in sorted(rows, key=lambda r: int(r["actuator"]))[1:]]
    assert g[0] < g[1]
    md = (out / "study.md").read_text()
    assert md.startswith("# Study:") and "2 actuators drawn (grid)" in md
    s = study_file.load(path)
    table = study_report.pd.read_csv(out / "study.csv", keep_default_na=False, na_values=["nan", ""])
    for stem, fig in study_report.figures(s, table, (None, None, "")).items():
        assert not legibility.problems(fig), (stem, legibility.problems(fig))
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != study.JOURNAL}
    assert study.main([str(path), "--out", str(out)]) == 0
    assert "0 computed now" in capsys.readouterr().out
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != study.JOURNAL} == before


def test_the_embedded_cluster_listens_on_loopback_over_tls_and_refuses_a_client_without_its_certificate(client):
    from dask.distributed import Client

    address = client.scheduler.address
    assert address.startswith("tls://127.0.0.1:")
    # one thread per worker, set in the workers: this process's numba setting is left as it was
    assert set(client.run(lambda: os.environ.get("NUMBA_NUM_THREADS")).values()) == {"1"}
    assert os.environ.get("NUMBA_NUM_THREADS") == NUMBA_BEFORE
    workers = client.scheduler_info()["workers"]
    assert workers and all(w.startswith("tls://127.0.0.1:") for w in workers)
    with pytest.raises(Exception):
        Client(address.replace("tls://", "tcp://"), timeout=2)
    from distributed.security import Security

    with pytest.raises(Exception):
        Client(address, security=Security.temporary(), timeout=2)  # a certificate of its own: not the cluster's
    # the plain-HTTP servers TLS does not cover (health, metrics, logs, call stacks) serve nothing
    import urllib.error
    import urllib.request

    ports = [client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.http_server.port)]
    ports += list(client.run(lambda dask_worker: dask_worker.http_server.port).values())
    for port in ports:
        for route in ("/health", "/json/identity.json", "/info/main/workers.html", "/metrics"):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(f"http://127.0.0.1:{port}{route}", timeout=5)
            assert err.value.code == 404, (port, route)


def test_a_killed_worker_does_not_lose_or_repeat_an_actuator(client, tmp_path):
    s = study_file.load(write_study(tmp_path, CHEAP.replace("{points}", "3")))
    pids = client.run(os.getpid)
    killed = []

    def kill_one(row):
        if not killed:
            victim = sorted(pids.values())[0]
            # its sandbox, mid-actuator or idle: orphaned, it must end too, not live on as a copy of the worker
            (orphans,) = [p for w, p in client.run(study_actuator.sandbox_pids).items() if pids[w] == victim]
            os.kill(victim, signal.SIGKILL)
            killed.append((victim, orphans))

    study.run(s, tmp_path / "out", client=client, on_row=kill_one)
    assert killed
    rows = journal(tmp_path / "out")
    assert sorted(int(r["actuator"]) for r in rows) == list(range(4))
    assert all(r["status"] == "ok" for r in rows), [(r["actuator"], r["error"]) for r in rows]
    (orphan,) = killed[0][1]  # the victim had started its actuator: its one sandbox runs
    deadline = time.monotonic() + 30
    while _alive(orphan) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _alive(orphan), f"the killed worker's sandbox {orphan} lives on"


def _alive(pid):
    """Whether process ``pid`` runs (a zombie, exited but not yet reaped, does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_an_interrupted_study_resumes_without_recomputing_or_duplicating(client, tmp_path):
    s = study_file.load(write_study(tmp_path, CHEAP.replace("{points}", "4")))
    out = tmp_path / "out"

    def interrupt(row, seen=[]):
        seen.append(row["actuator"])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        study.run(s, out, client=client, on_row=interrupt)
    first = (out / study.JOURNAL).read_text().splitlines(keepends=True)
    assert len(first) == 1 + 2 and not (out / "study.csv").exists()
    with open(out / study.JOURNAL, "a") as f:
        f.write(first[-1][: len(first[-1]) // 2])  # a line a kill cut short
    computed = []
    summary = study.run(s, out, client=client, on_row=lambda row: computed.append(row["actuator"]))
    assert summary["computed"] == 3 and len(computed) == 3
    assert all(r["status"] == "ok" for r in journal(out)), [(r["actuator"], r["error"]) for r in journal(out)]
    done = [int(line.split(",")[0]) for line in first[1:]]
    assert sorted(computed + done) == list(range(5))
    after = (out / study.JOURNAL).read_text().splitlines(keepends=True)
    assert after[:3] == first and len(after) == 1 + 5
    assert json.loads((out / study.IDENTITY).read_text())["actuators"] == 5


def test_a_folder_in_use_or_with_a_corrupt_journal_is_refused(tmp_path, capsys):
    path = write_study(tmp_path, CHEAP.replace("{points}", "1"))
    out = tmp_path / "out"
    out.mkdir()
    with study._only_run(out):  # another run holds the folder
        assert study.main([str(path), "--out", str(out)]) == 2
    assert "in use by another run" in capsys.readouterr().err
    s = study_file.load(path)
    (out / study.JOURNAL).write_text(",".join(study.header(s)) + "\n" + "0,ok\n")
    assert study.main([str(path), "--out", str(out)]) == 2
    assert "line 2 is not a row of this study" in capsys.readouterr().err
    (out / study.IDENTITY).write_text("{not json")
    assert study.main([str(path), "--out", str(out)]) == 2
    assert "is not a study's identity file" in capsys.readouterr().err


def test_a_folder_of_another_study_is_refused(tmp_path, capsys):
    a = write_study(tmp_path, CHEAP.replace("{points}", "2"), "a.toml")
    b = write_study(tmp_path, CHEAP.replace("{points}", "3"), "b.toml")
    out = tmp_path / "out"
    out.mkdir()
    (out / study.IDENTITY).write_text(json.dumps({"identity": study.identity(study_file.load(a))}))
    assert study.main([str(b), "--out", str(out)]) == 2
    assert "holds another study" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [study.IDENTITY]


# -- the report's arithmetic, against independent computations -------------------------------------------------------


def test_verdicts_and_the_bound_count_every_status_as_documented():
    s = study_actuator.suffix(15)
    statuses = ["found", "found", "above_range", "below_range", "torque_peak", "not_found", "found"]
    hz = [16.0, 14.0, np.nan, np.nan, np.nan, np.nan, 15.0]
    table = pd.DataFrame({f"guaranteed_Hz_multiharmonic_{s}": hz, f"guaranteed_status_multiharmonic_{s}": statuses})
    v = study_report.verdicts(table, "multiharmonic", 15, 15.0, (1.0, 40.0))
    assert v == [True, False, True, False, None, None, True]
    # a target outside the sweep range: a bandwidth beyond the range on its side decides nothing
    assert study_report.verdicts(table, "multiharmonic", 15, 0.5, (1.0, 40.0))[3] is None
    assert study_report.verdicts(table, "multiharmonic", 15, 45.0, (1.0, 40.0))[2] is None
    words = study_report._undecided(table, v, s, 3, 10)
    # 2 undecided of the 7 computed, 3 drawn but not computed; the bound: 3 of all 10
    assert (
        "2 computed draws undecided" in words and "3 not computed" in words and "3 of all 10 meet it (0.300)" in words
    )


@given(st.integers(0, 200), st.integers(1, 200))
def test_the_wilson_interval_is_scipys(k, n):
    k = min(k, n)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert np.allclose(study_report.wilson(k, n), (ci.low, ci.high), atol=1e-12)


@given(st.lists(st.tuples(st.integers(0, 20), st.integers(0, 20)), min_size=1, max_size=40))
def test_the_pareto_front_is_every_point_no_other_dominates(points):
    x, y = (np.array(v, dtype=float) for v in zip(*points))
    front = study_report.pareto(x, y)
    values = [(x[i], y[i]) for i in front]
    assert len(set(values)) == len(values) and values == sorted(values, key=lambda v: v[0])
    n = len(x)
    best = {
        (x[i], y[i])
        for i in range(n)
        if not any(x[j] <= x[i] and y[j] >= y[i] and (x[j] < x[i] or y[j] > y[i]) for j in range(n))
    }
    assert set(values) == best
