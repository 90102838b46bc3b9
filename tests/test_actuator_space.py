"""Every actuator a user can describe builds (issue 12).

Actuators drawn over the space of tests/actuator_space.py (the regression
ones that broke the build before, and some of the seeded survey), each
built through every stage with a small experiment; then the status columns
must say what the numbers do not. One of them is conftest's `small`, built
by make itself; the others run the commands `make -n all` prints in two
worker processes, each stage run as `python -m` would run it (figures are
drawn but not saved: saving is make's build's to test), and the
derivations stage rendered from the session's findings (its symbolic part
does not depend on the params, only its numbers do).
"""

import contextlib
import functools
import gc
import io
import multiprocessing
import re
import runpy
import sys
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

import actuator_space
import numpy as np
import pytest
from conftest import make
from test_build import RESULTS

from pipeline.build import graph
from pipeline.build.stage import read_csv
from pipeline.model import params as params_mod
from pipeline.model.result_names import POINT_STATUSES
from pipeline.solvers.bandwidth import STATUSES
from pipeline.solvers.crossings import CROSSING_STATUSES
from pipeline.solvers.harmonic_balance import HB_RTOL
from pipeline.solvers.simulate import CASE_STATUSES
from pipeline.solvers.stepped_sweep import START_STATES
from pipeline.stages.steady_state_branches import PIECE_ENDS, RESIDUAL_TOL

IN_PROCESS = [
    f"regression:{name}"
    for name in actuator_space.REGRESSION
    if name != actuator_space.SMALL_BUILD and name not in actuator_space.ISSUE_FILES
]
IN_PROCESS += [f"survey:a{i:02d}" for i in actuator_space.DRAWN_IN_TESTS]
CASES = [f"regression:{actuator_space.SMALL_BUILD} (make)"] + IN_PROCESS


def _params_text(case):
    kind, name = case.split(":")
    if kind == "regression":
        _, actuator, extra = actuator_space.REGRESSION[name]
        return actuator_space.small_toml_text(actuator, **extra) + actuator_space.REGRESSION_TABLES.get(name, "")
    return actuator_space.small_toml_text(actuator_space.stored()[int(name[1:])])


def _commands(params_path, out):
    """(module, argv) of every stage `make all` would run, in its order."""
    lines = make("-n", "all", f"PARAMS={params_path}", f"OUT={out}").stdout.splitlines()
    # a recipe line: variable assignments (the kernels' thread count), then .venv's python ... -m module args
    found = [
        re.match(r"^(?:\w+=\S* )*\S+/python (?:.* )?-m ((?:pipeline|derivations)\.\S+) (.*)$", line) for line in lines
    ]
    commands = [(m.group(1), m.group(2).split()) for m in found if m]
    # every stage, or the builds would pass with nothing built
    assert {s.module for s in graph.stages() if s.folder != "shared"} <= {c[0] for c in commands}, lines
    return commands


def _run_stage(module, args):
    """Run one stage's command (module, argv) in this interpreter, its figures drawn without saving.

    Each figure is checked for legibility at the paper's width instead
    (tests/legibility.py); what it finds goes to FIGS/<stem>.legibility.txt.
    """
    import legibility

    from pipeline.figures import style

    def check(fig, path, **kwargs):  # style.save's PDF, laid out
        (path.parent / f"{path.stem}.legibility.txt").write_text(
            "".join(f"{path.stem}: {p}\n" for p in legibility.problems(fig))
        )

    style._save = check
    style._save_png = lambda *_: None  # the PNG renders the PDF, which is not saved
    style._copy_saved = lambda *_: None  # a figure under a second name: checked once, nothing saved to copy
    for d in args[1:]:
        Path(d).mkdir(parents=True, exist_ok=True)
    argv, sys.argv = sys.argv, [module] + args
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            # the module runs afresh as __main__ beside its imported copy, as intended
            warnings.filterwarnings(
                "ignore", message=".*found in sys.modules after import of package", category=RuntimeWarning
            )
            runpy.run_module(module, run_name="__main__", alter_sys=False)
    except SystemExit as done:
        if done.code not in (0, None):
            raise
    finally:
        sys.argv = argv


def _run_builds(builds, workers=2):
    """Run every build's stage commands on ``workers`` forked processes, each stage once what it reads is written.

    ``builds`` is a list of (module, argv) lists, one per OUT. A stage's
    prerequisites are the stages of its own build that write what it
    READS (pipeline.build.graph, as make's rules); of the ready stages, the one
    with the longest chain of stages waiting on it goes first, as the
    builds' wall time is that chain's.
    """
    stages = {s.module: s for s in graph.stages()}
    tasks = [(b, module, args) for b, commands in enumerate(builds) for module, args in commands]
    writes = {
        (b, name): i
        for i, (b, module, _) in enumerate(tasks)
        if stages[module].folder == "results"
        for name in stages[module].outputs
    }
    needs = [{writes[b, name] for name in stages[module].reads if (b, name) in writes} for b, module, _ in tasks]
    waiting = [[j for j, n in enumerate(needs) if i in n] for i in range(len(tasks))]

    @functools.cache
    def chain(i):
        return 1 + max((chain(j) for j in waiting[i]), default=0)

    done, running = set(), {}
    # what the workers inherit, hidden from their garbage collector (as pipeline/build/fork_server.py does)
    gc.collect()
    gc.freeze()
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork")) as pool:
        while len(done) < len(tasks):
            ready = sorted(
                (i for i in range(len(tasks)) if i not in done and i not in running.values() and needs[i] <= done),
                key=lambda i: (-chain(i), i),
            )
            for i in ready[: workers - len(running)]:
                running[pool.submit(_run_stage, *tasks[i][1:])] = i
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                future.result()  # a stage that failed fails the fixture, with its traceback
                done.add(running.pop(future))


def build_in_process(cases, tmp_path_factory, findings):
    """{case: (params, results, figs)} of every in-process build of ``cases``."""
    from derivations import report
    from pipeline.build import stage

    jobs, out = [], {}
    for case in cases:
        root = tmp_path_factory.mktemp(case.replace(":", "_"))
        path = root / "params.toml"
        path.write_text(_params_text(case))
        commands = _commands(path, root / "out")
        deriv = [c for c in commands if c[0] == "derivations.report"]
        for _, args in deriv:
            Path(args[1]).mkdir(parents=True, exist_ok=True)
            with contextlib.redirect_stdout(io.StringIO()):
                stage.main(lambda p: report.render(list(findings.values()), p), args)
        # SymPy's findings: the session's
        jobs.append([c for c in commands if c[0] not in ("derivations.report", "derivations.findings")])
        out[case] = (params_mod.load(path), root / "out" / "results", root / "out" / "paper_figs")
    _run_builds(jobs)
    return out


@pytest.fixture(scope="module")
def in_process(tmp_path_factory, findings):
    return build_in_process(IN_PROCESS, tmp_path_factory, findings)


@pytest.fixture(scope="module", params=CASES)
def built(request, small):
    if request.param.endswith("(make)"):
        path, out = small
        return params_mod.load(path), out / "results", out / "paper_figs"
    return request.getfixturevalue("in_process")[request.param]


def test_the_stored_list_is_the_seeded_draw():
    # the list the survey and these tests use is what the generator draws from SEED
    assert actuator_space.stored() == actuator_space.survey()
    assert len(actuator_space.stored()) == actuator_space.COUNT


def test_the_stored_params_files_are_the_seeded_draw():
    # the widened survey (issue 32): tests/data/params_space/ is what the generator draws, each file accepted
    texts, _ = actuator_space.params_survey()
    assert actuator_space.stored_params() == texts
    assert len(texts) == actuator_space.PARAMS_COUNT
    drawn = [params_mod.parse(t) for t in texts]
    # it spans the experiment block, not only the actuator: 1 to 9 amplitudes, ranges from 1-2 Hz to 80 Hz
    assert {len(p.experiment.torque_amplitudes_Nm) for p in drawn} >= {1, 9}
    assert (
        min(p.experiment.sweep_freq_min_Hz for p in drawn) == 1
        and max(p.experiment.sweep_freq_max_Hz for p in drawn) > 60
    )
    assert {len(p.experiment.sweep_freq_steps_Hz) for p in drawn} == {1, 2}


def test_every_figure_is_legible(built):
    # drawn for this actuator: at 205 pt wide, no text below 7 pt, cut off or colliding
    _, _, figs = built
    reports = sorted(figs.glob("*.legibility.txt"))
    if not list(figs.glob("*.pdf")):  # an in-process build checks each figure instead of saving it; make's build saves
        assert reports
    assert "".join(r.read_text() for r in reports) == ""


def test_every_result_is_written(built):
    _, results, figs = built
    for name in RESULTS:
        assert (results / name).stat().st_size > 0, name
    assert (figs / "REPORT.md").stat().st_size > 0 and (figs / "manifest.json").stat().st_size > 0


def _columns(path):
    c = read_csv(path)
    return {k: np.array(v) for k, v in c.items()}


def _floats(x):
    return np.array(x, dtype=float)


def test_branch_statuses_are_consistent(built):
    params, results, _ = built
    b, p = _columns(results / "nfr_branches.csv"), _columns(results / "nfr_pieces.csv")
    assert set(b["status"]) <= set(POINT_STATUSES)
    assert set(p["from_end"]) | set(p["to_end"]) <= set(PIECE_ENDS)
    residual, omitted = _floats(b["residual"]), _floats(b["omitted"])
    ok = b["status"] == "ok"
    assert np.all(residual[ok] <= RESIDUAL_TOL)
    assert np.all(~(omitted[ok] > HB_RTOL))  # NaN for the one-harmonic balances
    for a in params.experiment.torque_amplitudes_Nm:
        for m in ("df_maclaurin", "df_exact", "multiharmonic"):
            mine = (p["method"] == m) & (_floats(p["amplitude_Nm"]) == a)
            assert mine.any(), (a, m)  # every branch is accounted for, found or not
            rows = (b["method"] == m) & (_floats(b["amplitude_Nm"]) == a)
            assert _floats(p["points"][mine]).sum() == rows.sum()
            pieces = p["piece"][mine].astype(int)
            assert list(pieces) == list(range(pieces.size))
            found = p["from_end"][mine] != "not_found"
            # a piece's ends are where its points are
            for k in np.flatnonzero(found):
                f = _floats(b["freq_Hz"][rows][b["piece"][rows].astype(int) == pieces[k]])
                assert f[0] == _floats(p["from_Hz"][mine])[k] and f[-1] == _floats(p["to_Hz"][mine])[k]
            # a torque-peak end lies at the torque-peak deflection
            ends = found & ((p["from_end"][mine] == "torque_peak") | (p["to_end"][mine] == "torque_peak"))
            if ends.any():
                deflection = _floats(b["deflection_rad"][rows])
                assert np.max(deflection) == pytest.approx(params.nsee.peak_deflection, rel=1e-9)


def test_folds_and_bandwidths_carry_a_status_for_every_gap(built):
    params, results, _ = built
    exp = params.experiment
    folds, bw = _columns(results / "folds.csv"), _columns(results / "bandwidth.csv")
    for table, pairs in (
        (folds, (("jump_down_Hz", "jump_down_status"), ("jump_up_Hz", "jump_up_status"))),
        (bw, (("guaranteed_Hz", "guaranteed_status"), ("best_case_Hz", "best_case_status"))),
    ):
        for value, status in pairs:
            x, s = _floats(table[value]), table[status]
            assert set(s) <= set(STATUSES)
            assert np.all(np.isfinite(x[s == "found"]))
            assert np.all((x[s == "found"] >= exp.sweep_freq_min_Hz - 1) & (x[s == "found"] <= exp.sweep_freq_max_Hz))
            assert np.all(np.isnan(x[~np.isin(s, ("found", "torque_peak"))]))
    nfr = (results / "nfr.md").read_text()
    if np.any(bw["guaranteed_status"][bw["method"] == "multiharmonic"] == "above_range"):
        assert "raise experiment.sweep_freq_max_Hz" in nfr
    if np.any(bw["best_case_status"] == "torque_peak"):
        assert "torque-peak deflection" in nfr


def test_table2_says_why_a_crossing_is_missing(built):
    params, results, figs = built
    t2 = _columns(results / "table2.csv")
    assert set(t2["status"]) <= set(CROSSING_STATUSES)
    x = _floats(t2["reproduced_Hz"])
    assert np.array_equal(np.isfinite(x), t2["status"] == "found")
    md = (results / "table2.md").read_text()
    # REPORT.md's Table II: no published value for this actuator, and every missing crossing says why
    side = (figs / "REPORT.md").read_text().split("## Table II, side by side", 1)[1].split("\n## ", 1)[0]
    rows = {
        line.split(" | ")[0].strip("| "): [c.strip() for c in line.strip("|").split("|")[1:]]
        for line in side.splitlines()
        if ", paper |" in line or ", reproduced |" in line
    }
    assert all(set(cells) == {"n/a"} for name, cells in rows.items() if name.endswith("paper")), rows
    words = {s.replace("_", " ") for s in CROSSING_STATUSES if s != "found"}
    assert all(
        c in words or re.fullmatch(r"\d+\.\d", c)
        for name, cells in rows.items()
        if name.endswith("reproduced")
        for c in cells
    ), rows
    if np.any(t2["status"] == "above_range"):
        assert f"no 0 dB crossing up to {params.experiment.sweep_freq_max_Hz:g} Hz" in md
        assert "no 0 dB crossing up to" in (figs / "REPORT.md").read_text()


def test_time_domain_statuses_match_their_columns(built):
    params, results, _ = built
    peak = params.nsee.peak_deflection
    for name in ("fa_phs.csv", "fa_dfs.csv", "stepped_sweeps.csv"):
        c = _columns(results / name)
        assert set(c["status"]) <= set(CASE_STATUSES), name
        beyond = _floats(c["deflection_max_rad"]) > peak
        assert np.array_equal(c["status"] == "beyond_torque_peak", beyond), name
        settled = c["settled"] == "true"
        assert np.all(np.isin(c["status"][~beyond & ~settled], ("unsettled", "drifting"))), name
        periods = c["steady_periods"].astype(int)
        assert np.all((c["status"] == "subharmonic") == (~beyond & settled & (periods > 1))), name
    s = _columns(results / "stepped_sweeps.csv")
    assert set(s["start"]) <= set(START_STATES)
    assert np.all((s["start"] == "previous_step") == (s["step"].astype(int) > 1))


def test_families_beyond_the_cap_are_recorded_not_dropped(built):
    # issue 32: at most max_families_per_amplitude families per amplitude and kind are tried, from the highest-frequency
    # bifurcation point down; every point left is a `capped` row, born below every point tried, and nfr.md says so
    params, results, _ = built
    cap = params.continuation.max_families_per_amplitude
    asym, sub = _columns(results / "asymmetric_ranges.csv"), _columns(results / "subharmonic_ranges.csv")
    doubled = np.char.startswith(sub["origin"].astype(str), "period_doubling")
    groups = [(asym, asym["amplitude_Nm"] == a) for a in set(asym["amplitude_Nm"])]
    groups += [
        (sub, doubled & (sub["amplitude_Nm"] == a) & (sub["origin"] == o))
        for a, o in set(zip(sub["amplitude_Nm"][doubled], sub["origin"][doubled]))
    ]
    capped_any = False
    for table, rows in groups:
        tried, capped = rows & (table["status"] != "capped"), rows & (table["status"] == "capped")
        assert tried.sum() <= cap
        if capped.any():
            capped_any = True
            if tried.any():  # none is, where the amplitude's earlier orbits took every family
                assert _floats(table["born_Hz"][capped]).max() < _floats(table["born_Hz"][tried]).min()
    for a in set(sub["amplitude_Nm"]):  # the cap holds per amplitude across the orbits doubled too
        assert np.sum(doubled & (sub["amplitude_Nm"] == a) & (sub["status"] != "capped")) <= cap
    nfr = (results / "nfr.md").read_text()
    assert capped_any == ("status `capped`" in nfr)
    if "regression_many_families" in params.source:  # the REGRESSION case, built in process
        assert capped_any and cap == 2  # the case exists to meet the cap its own file sets


def test_reports_have_no_bare_nan(built):
    _, results, figs = built
    for text in (
        (results / "nfr.md").read_text(),
        (results / "table2.md").read_text(),
        (figs / "REPORT.md").read_text(),
    ):
        assert not re.search(r"\bnan\b", text, re.I)


def test_no_csv_has_an_unexplained_nan(built):
    # a NaN is either a column that does not apply to the row's method, or has a status beside it
    _, results, _ = built
    explained = {
        "omitted",
        "critical_multiplier",
        "mean_stiffness_Nm_per_rad",
        "paper_Hz",
        "difference_Hz",
        "variant_max_abs_dev_Hz",
        "variant_rms_dev_Hz",
        # deliverable_torque.csv: the folds' span where `folds` counts none
        "fold_min_Nm",
        "fold_max_Nm",
    }
    statuses = {
        "jump_down_Hz": "jump_down_status",
        "jump_up_Hz": "jump_up_status",
        "guaranteed_Hz": "guaranteed_status",
        "every_family_Hz": "every_family_status",
        "best_case_Hz": "best_case_status",
        "reproduced_Hz": "status",
        "from_Hz": "from_end",
        "to_Hz": "to_end",
        "bandwidth_3dB_Hz": "bandwidth_status",
        **{f"{m}_zero_db_Hz": f"{m}_zero_db_status" for m in ("df_paper", "df_exact", "secant", "linear_spring")},
        "zero_db_Hz": "zero_db_status",
        "freq_exact_Hz": "exact_status",
        **dict.fromkeys(("freq_hb_Hz", "hb_residual", "hb_omitted"), "status"),  # backbones.csv
        **dict.fromkeys(
            ("amplitude_Nm", "freq_Hz", "deflection_rad", "residual"), "status"
        ),  # fold_curves.csv's no_fold rows
        # the families' ranges: no stable point, no from-rest run on it, not born at a bifurcation, not rejoined
        **dict.fromkeys(("stable_from_Hz", "stable_to_Hz"), "stable_runs"),
        **dict.fromkeys(("from_rest_from_Hz", "from_rest_to_Hz"), "from_rest_runs"),
        "born_Hz": "origin",
        "rejoin_gap_Hz": "end",
        "ends_Hz": "status",
        # the drive's figures at a bandwidth (controller.csv) or a guaranteed bandwidth (datasheet.csv)
        **{
            f"bandwidth_{k}": "bandwidth_status"
            for k in ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W", "saturated_share")
        },
        **dict.fromkeys(
            ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W", "stored_energy_J"), "status"
        ),
        # deliverable_torque.csv: no orbit within the limits at all
        **{
            f"{fig}_{k}": f"{fig}_limit"
            for fig in ("guaranteed", "best_case")
            for k in ("Nm", "input_Nm", "peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W")
        },
    }
    for path in sorted(results.glob("*.csv")):
        c = _columns(path)
        for name, col in c.items():
            bad = np.array([v == "nan" for v in col])
            if not bad.any() or name in explained:
                continue
            assert name in statuses, (path.name, name)
            status = statuses[name] if statuses[name] in c else "status"  # a family range table's row status
            assert not np.any(np.isin(c[status][bad], ("found", "ok", "rejoined"))), (path.name, name)


def test_the_controller_records_what_it_could_not_measure(built):
    _, results, _ = built
    c = _columns(results / "controller.csv")
    bw = _floats(c["bandwidth_3dB_Hz"])
    assert set(c["bandwidth_status"]) <= {"found", "above_range", "below_range"}
    assert np.array_equal(np.isfinite(bw), c["bandwidth_status"] == "found")
    assert set(c["closed_loop"]) <= {"bounded", "diverged"}
    assert np.all(np.isfinite(_floats(c["rms_error_rel"])[c["closed_loop"] == "bounded"]))


# -- each solver over the same space (fast properties) -----------------------


def _space():
    """A hypothesis strategy over the actuator space of tests/actuator_space.py."""
    from hypothesis import strategies as st

    def build(J, D, n, k_s, R, share, top):
        from pipeline.model.elastic_element import NSEE
        from pipeline.model.params import Actuator

        nsee = NSEE(n, k_s * 1e3, R * 1e-3, share * R * 1e-3)
        return Actuator(J, D), nsee, min(top * nsee.max_static_torque, actuator_space.TOP_MAX_NM)

    log = lambda lo, hi: st.floats(np.log(lo), np.log(hi)).map(np.exp)  # noqa: E731
    return st.builds(
        build,
        log(1e-3, 2e-2),
        log(0.02, 0.3),
        st.integers(2, 8),
        st.floats(5, 60),
        st.floats(40, 120),
        st.floats(0.3, 0.85),
        st.floats(0.005, 0.4),
    )


def test_inversion_round_trips_over_the_space():
    # eq. (nr) iterated: the static torque of A(A_tau) is A_tau, for both laws
    from hypothesis import given, settings

    from pipeline.model.describing_function import amplitude_from_torque

    @settings(max_examples=60, deadline=None)
    @given(_space())
    def check(case):
        _, nsee, top = case
        A_tau = top * np.array([1e-3, 0.1, 0.5, 1.0])
        for name in ("exact", "maclaurin"):
            law = nsee.law(name)
            if law.torque(law.theta_max) < A_tau[-1]:
                continue  # the Maclaurin law peaks lower than the exact one
            A = amplitude_from_torque(law, A_tau)
            np.testing.assert_allclose(law.torque(A), A_tau, rtol=1e-12)

    check()


def test_df_balance_folds_and_limits_hold_over_the_space():
    # a fold: d omega / d phi = 0 there, omega extremal; a range limit: A = A_max; every point solves the balance
    from hypothesis import given, settings

    from pipeline.model import describing_function
    from pipeline.solvers import first_harmonic as fh

    @settings(max_examples=15, deadline=None)
    @given(_space())
    def check(case):
        act, nsee, top = case
        law = describing_function.df_law(nsee, "exact")
        curve, folds, limits = fh.response_curve(law, act.J_act, act.D_act, top)
        assert np.max(np.abs(curve["residual"])) < 1e-12
        assert np.all(curve["A"] <= law.A_max)
        for f in folds:
            scale = f.omega / 1e-3
            slope = fh.domega_dphi(law, act.J_act, act.D_act, top, np.array([f.phi - 1e-7, f.phi + 1e-7]))
            assert abs(slope).max() < 1e-3 * scale  # d omega / d phi passes through 0
            assert np.sign(slope[0]) != np.sign(slope[1])
        for x in limits:
            h = (
                law.N(np.array([x.A]))[0] * x.A
                - top * np.cos(x.phi)
                - act.J_act * (top * np.sin(x.phi) / act.D_act) ** 2 / x.A
            )
            assert x.A == law.A_max and abs(h) <= 1e-9 * top

    check()


def test_df_fold_curves_and_their_folds_hold_over_the_space():
    # the fold_curves stage's DF part never raises (issue 32): along each root's run the sampled discriminant stays
    # >= 0 (no gap bridged), and every fold folds_at gives at the stage's amplitudes is a fold of the branch there
    from hypothesis import example, given, settings

    from pipeline.model import describing_function
    from pipeline.model.elastic_element import NSEE
    from pipeline.model.params import Actuator
    from pipeline.solvers import df_fold_curves
    from pipeline.solvers import first_harmonic as fh
    from pipeline.stages import fold_curves

    gap = actuator_space.REGRESSION["fold_gap"][1]
    gap_nsee = NSEE(gap["n_springs"], gap["k_s_N_per_mm"] * 1e3, gap["R_mm"] * 1e-3, gap["r_mm"] * 1e-3)

    @settings(max_examples=4, deadline=None)
    @given(_space())
    @example((Actuator(gap["J_act_kgm2"], gap["D_act_Nm_s_per_rad"]), gap_nsee, gap["torque_amplitudes_Nm"][-1]))
    def check(case):
        act, nsee, top = case
        for name in ("maclaurin", "exact"):
            law = describing_function.df_law(nsee, name)
            c = df_fold_curves.fold_curve(
                law, act.J_act, act.D_act, np.geomspace(1e-3, 1.0, fold_curves.DF_FOLD_POINTS) * law.A_max
            )
            same = (c["root"][:-1] == c["root"][1:]) & (c["kind"][:-1] != "cusp") & (c["kind"][1:] != "cusp")
            for i in np.flatnonzero(same):
                assert (
                    df_fold_curves.fold_roots(law, act.J_act, act.D_act, np.linspace(c["A"][i], c["A"][i + 1], 50))[
                        "discriminant"
                    ].min()
                    >= 0
                )
            for A_tau in np.geomspace(fold_curves.GRID_FROM, 1.0, 12) * top:
                folds = None
                for kind, omega in zip(
                    ("jump_down", "jump_up"), df_fold_curves.folds_at(law, act.J_act, act.D_act, A_tau, c)
                ):
                    if np.isfinite(omega):
                        folds = folds or fh.response_curve(law, act.J_act, act.D_act, A_tau, fh.phase_grid(2001))[1]
                        assert min(abs(f.omega / omega - 1) for f in folds if f.kind == kind) < 1e-6, (
                            name,
                            A_tau,
                            kind,
                        )

    check()


def test_harmonic_balance_converges_or_records_over_the_space():
    # the continuation never raises: each piece ends with a recorded status, and every point it keeps solves the balance
    from dataclasses import replace

    from hypothesis import given, settings

    from pipeline.solvers import branch_continuation, harmonic_balance, orbit_measures

    @settings(max_examples=5, deadline=None)
    @given(_space())
    def check(case):
        act, nsee, top = case
        b = branch_continuation.branch(nsee, act.J_act, act.D_act, top, 2 * np.pi * 5.0, 2 * np.pi * 15.0)
        assert b.ends or b.failures
        assert {e["status"] for e in b.ends} <= set(branch_continuation.END_STATUSES)
        for x, w, H in zip(b.coefficients, b.omega, b.harmonics):
            R = harmonic_balance.residual(replace(b.problem, harmonics=int(H)), x[: 2 * H], w)[0]
            assert np.linalg.norm(R) <= 10 * branch_continuation.NEWTON_TOL * top
        assert np.all(
            orbit_measures.deflection_amplitude(b.problem, b.coefficients) <= nsee.peak_deflection * (1 + 1e-9)
        )

    check()
