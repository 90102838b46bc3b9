"""Beyond the paper: the orbit families off the primary branch and the time domain on them (issue 16, item 1).

The balance over every harmonic against the half-wave symmetric one where
the orbit is symmetric; branch switching at the symmetry-breaking points
(the null vector); the symmetry that maps a family onto its mirror image;
an asymmetric orbit against shooting with DOP853 (closure and
multipliers); every settled time-domain steady state of the paper's
actuator against the stable branches, by gain and by deflection; and, on a
survey actuator whose asymmetric family doubles its period, the 1:2 family
born there against shooting and against a run from rest that settles on it.
"""

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import survey_params

from pipeline.build.stage import read_columns
from pipeline.solvers import branch_continuation, floquet, harmonic_balance, orbit_families, orbit_measures, shooting
from pipeline.solvers import branch_switching as bs
from pipeline.solvers.simulate import simulate
from pipeline.stages import steady_state_branches


@pytest.fixture(scope="module")
def breaking(reference, paper):
    """The symmetry-breaking points of +-15 N m, as (Problem, x, omega), in frequency order."""
    orbits = json.loads((reference / "results" / "nfr_orbits.json").read_text())
    records = [
        r for r in orbits["bifurcation_points"] if r["kind"] == "symmetry_breaking" and r["amplitude_Nm"] == 15.0
    ]
    return [orbit_families.from_record(paper, r) for r in sorted(records, key=lambda r: r["freq_Hz"])]


@pytest.fixture(scope="module")
def family15(paper, breaking):
    f_min, f_max = paper.experiment.sweep_freq_min_Hz, paper.experiment.sweep_freq_max_Hz
    full, z = bs.embed_symmetric(*breaking[0][:2])
    partners = [(bs.embed_symmetric(p, x)[1], w) for p, x, w in breaking[1:]]
    return bs.family(
        full, z, breaking[0][2], 0, (2 * np.pi * f_min, 2 * np.pi * f_max), paper.nsee.peak_deflection, partners
    )


def test_full_balance_of_a_symmetric_orbit_is_the_symmetric_balance(breaking):
    # embedded over every order, the symmetric orbit's residual is the symmetric balance's on the odd
    # orders and zero on the even ones (the mean's included); b_0's row is b_0
    problem, x, omega = breaking[0]
    x = x * 1.01  # off the orbit: the residuals are not zero
    full, z = bs.embed_symmetric(problem, x)
    R, R_x, _ = harmonic_balance.residual(full, z, omega)
    R_sym, R_x_sym, _ = harmonic_balance.residual(problem, x, omega)
    odd = 2 * problem.orders
    scale = np.abs(R_sym).max()
    assert (
        np.abs(R[odd] - R_sym[0::2]).max() <= 1e-10 * scale and np.abs(R[odd + 1] - R_sym[1::2]).max() <= 1e-10 * scale
    )
    assert np.abs(bs.part(full, R, 0)).max() <= 1e-12 * scale
    rows = np.concatenate([odd, odd + 1])
    cols = np.concatenate([np.arange(0, x.size, 2), np.arange(1, x.size, 2)])
    assert np.abs(R_x[np.ix_(rows, rows)] - R_x_sym[np.ix_(cols, cols)]).max() <= 1e-9 * np.abs(R_x_sym).max()


def test_the_full_jacobian_is_its_derivative(breaking, family15):
    # the numpy AFT over every order against central differences, at an asymmetric orbit
    p, X, omega = family15["problem"], family15["coefficients"], family15["omega"]
    i = X.shape[0] // 2
    x, w = X[i], omega[i]
    _, R_x, R_w = harmonic_balance.residual(p, x, w)
    h = 1e-7 * np.abs(x).max()
    for j in (0, 2, 3, 5):  # the mean, order 1, order 2
        e = np.zeros(x.size)
        e[j] = h
        fd = (harmonic_balance.residual(p, x + e, w)[0] - harmonic_balance.residual(p, x - e, w)[0]) / (2 * h)
        assert fd == pytest.approx(R_x[:, j], abs=1e-6 * np.abs(R_x).max())
    fd_w = (harmonic_balance.residual(p, x, w * (1 + 1e-7))[0] - harmonic_balance.residual(p, x, w * (1 - 1e-7))[0]) / (
        2e-7 * w
    )
    assert fd_w == pytest.approx(R_w, abs=1e-6 * np.abs(R_w).max())


def test_branch_switching_leaves_along_an_even_null_vector(breaking):
    # at the symmetry-breaking point the full Jacobian is singular in the even orders only;
    # the first orbit off it has a mean offset and solves the full balance
    problem, x, omega = breaking[0]
    cont, (y1, t1, H), ratio = bs.switch(*bs.embed_symmetric(problem, x), omega, 0)
    assert ratio < 1e-6
    full = cont.arc(H).p
    x1, w1 = y1[:-1] * full.x_ref, y1[-1] * full.omega_ref
    assert (
        np.linalg.norm(harmonic_balance.residual(full, x1, w1)[0]) <= 10 * branch_continuation.NEWTON_TOL * full.A_tau
    )
    assert abs(orbit_families.mean_deflection(x1)[0]) > 1e-4 * full.x_ref
    assert w1 == pytest.approx(breaking[0][2], rel=1e-3)


def test_the_mirror_image_of_an_asymmetric_orbit_is_an_orbit(family15):
    # S: theta(t) -> -theta(t + T/2) flips the even coefficients: a balance of the same gain and deflection
    i = family15["omega"].size // 2
    h = int(family15["harmonics"][i])  # the orbit's own truncation, where it balances
    p = replace(family15["problem"], harmonics=h)
    x, omega = family15["coefficients"][i, : 2 * h], family15["omega"][i]
    mirror = x * np.where(p.orders % 2 == 0, -1.0, 1.0).repeat(2)
    assert orbit_families.mean_deflection(mirror)[0] == -orbit_families.mean_deflection(x)[0] != 0
    assert np.linalg.norm(harmonic_balance.residual(p, x, omega)[0]) <= 10 * branch_continuation.NEWTON_TOL * p.A_tau
    assert (
        np.linalg.norm(harmonic_balance.residual(p, mirror, omega)[0]) <= 10 * branch_continuation.NEWTON_TOL * p.A_tau
    )
    assert orbit_measures.gain_rms(p, mirror[None])[0] == pytest.approx(
        orbit_measures.gain_rms(p, x[None])[0], rel=1e-12
    )
    assert orbit_measures.deflection_amplitude(p, mirror[None])[0] == pytest.approx(
        orbit_measures.deflection_amplitude(p, x[None])[0], rel=1e-12
    )


def test_an_asymmetric_orbit_closes_in_the_exact_model_with_its_multipliers(paper, family15):
    # solve_ivp (DOP853, rtol 1e-11) from the balance's initial state, with the variational equation:
    # back to the start after one period, and the monodromy's multipliers are the balance's
    p, X, omega = family15["problem"], family15["coefficients"], family15["omega"]
    i = X.shape[0] // 2
    theta0, v0 = (float(c[0]) for c in orbit_measures.initial_state(p, X[i : i + 1], omega[i]))
    M, end = shooting.monodromy(paper.nsee, p.J, p.D, p.A_tau, omega[i], theta0, v0)
    size = orbit_measures.deflection_amplitude(p, X[i : i + 1])[0]
    assert np.hypot(end[0] - theta0, (end[1] - v0) / omega[i]) <= 1e-7 * size
    mu_hb = np.sort_complex(floquet.floquet_multipliers(p, X[i : i + 1], omega[i : i + 1])[0])
    mu_shot = np.sort_complex(np.linalg.eigvals(M).astype(complex))
    assert np.abs(mu_hb - mu_shot).max() <= 1e-5
    assert np.abs(mu_hb).max() < 1  # stable, as the time domain finds it


def test_the_family_rejoins_the_symmetric_orbits_at_the_other_symmetry_breaking_point(family15, breaking):
    # from the family's coefficients, not its end flags: the asymmetric part (the even orders, the mean among them)
    # grows from zero at the first point and falls back towards zero; on the pitchfork's parabola through its last
    # two orbits (omega linear in the part's square) it vanishes at the other point the symmetric branch located
    X, omega, H = family15["coefficients"], family15["omega"], family15["harmonics"]
    even = np.array(
        [np.linalg.norm(np.concatenate([x[2 * k : 2 * k + 2] for k in range(0, h, 2)])) for x, h in zip(X, H)]
    )
    inner = even[1:-1]
    assert inner.min() > 0 and np.argmax(inner) not in (0, inner.size - 1)  # it rises, then falls
    (w_a, w_b), (e_a, e_b) = omega[-3:-1], even[-3:-1] ** 2
    w_zero = w_b - (w_b - w_a) * e_b / (e_b - e_a)
    assert w_zero == pytest.approx(breaking[1][2], rel=1e-6)
    # and the orbits it leaves and meets are the symmetric ones at the two points
    for x, (problem, z, _) in ((X[0], breaking[0]), (X[-1], breaking[1])):
        full, embedded = bs.embed_symmetric(problem, z)
        assert np.linalg.norm(x[: embedded.size] - embedded) <= 1e-6 * np.linalg.norm(embedded)


def test_asymmetric_families_of_the_paper_actuator(reference):
    # one family per amplitude with a symmetry-breaking pair, each from one point of the pair to the other
    r = read_columns(reference / "results" / "asymmetric_ranges.csv")
    b = read_columns(reference / "results" / "bifurcations.csv")
    c = read_columns(reference / "results" / "asymmetric.csv")
    sb = (b["kind"] == "symmetry_breaking") & (b["family"] == "symmetric")
    assert set(r["status"]) == {"found"} and set(r["end"]) == {"rejoined"}
    for a, born, ends in zip(r["amplitude_Nm"], r["born_Hz"], r["ends_Hz"]):
        assert sorted([born, ends]) == pytest.approx(np.sort(b["freq_Hz"][sb & (b["amplitude_Nm"] == a)]), rel=1e-12)
    assert set(c["status"]) == {"ok"} and np.max(c["residual"]) < 1e-10


def _stable_states(table, changes_hz=()):
    """(freq, gain, deflection) of each run of consecutive stable points of a branch table; a fold ends one run and begins the next.

    A run next to an unstable point of its piece reaches a stability change (a located bifurcation) that lies
    between the two, its gain and deflection interpolated there.
    """
    piece = table["piece"] if "piece" in table else table["family"]
    fold = (
        table["fold"]
        if "fold" in table
        else np.where(np.isin(table["point"], ("jump_down", "jump_up")), table["point"], "")
    )
    runs, run = [], []
    for i in range(table["freq_Hz"].size):
        if run and (table["stable"][i] != "true" or piece[i] != piece[run[-1]]):
            runs.append(run)
            run = []
        if table["stable"][i] == "true":
            run.append(i)
            if fold[i] != "":
                runs.append(run)
                run = [i]
    runs.append(run)
    out = []
    for r in (r for r in runs if len(r) >= 2):
        cols = [list(table[k][r]) for k in ("freq_Hz", "gain_dB", "deflection_rad")]
        for end, nb in ((r[0], r[0] - 1), (r[-1], r[-1] + 1)):
            if 0 <= nb < table["freq_Hz"].size and piece[nb] == piece[end] and table["stable"][nb] != "true":
                f0, f1 = table["freq_Hz"][end], table["freq_Hz"][nb]
                for fc in (c for c in changes_hz if min(f0, f1) < c < max(f0, f1)):
                    w = (fc - f0) / (f1 - f0)
                    for col, k in zip(cols, ("freq_Hz", "gain_dB", "deflection_rad")):
                        col.append(fc if k == "freq_Hz" else (1 - w) * table[k][end] + w * table[k][nb])
        out.append(tuple(np.array(c) for c in cols))
    return out


def _on_a_stable_run(runs, f, gain, deflection):
    for fr, g, d in runs:
        order = np.argsort(fr)
        if fr.min() - 1e-9 <= f <= fr.max() + 1e-9:
            if (
                abs(np.interp(f, fr[order], g[order]) - gain) < 0.2
                and abs(np.interp(f, fr[order], d[order]) / deflection - 1) < 0.02
            ):
                return True
    return False


def test_every_settled_period_one_state_lies_on_a_stable_branch(reference):
    # every stepped-sweep step and from-rest run that settled on a period-1 orbit: on a stable symmetric
    # branch or a stable asymmetric family at its frequency, within 0.2 dB in gain and 2 % in max |theta|
    # (a step within the sweep's 0.01 Hz fold location of a branch's end counts at that end; a run's stable
    # orbits begin at the located bifurcation, between two of the continuation's points)
    br = read_columns(reference / "results" / "nfr_branches.csv")
    asym = read_columns(reference / "results" / "asymmetric.csv")
    bif = read_columns(reference / "results" / "bifurcations.csv")
    changes = (bif["status"] != "not_located") & np.isin(bif["kind"], ("symmetry_breaking", "period_doubling"))
    on_asymmetric = 0
    for name, gain in (("stepped_sweeps.csv", "gain_dB"), ("fa_phs.csv", "gain_steady_dB")):
        st = read_columns(reference / "results" / name)
        settled = np.flatnonzero((st["status"] == "settled") & (st["steady_periods"] == 1))
        assert settled.size > 100
        for a in np.unique(st["amplitude_Nm"][settled]):
            hb = {k: v[(br["method"] == "multiharmonic") & (br["amplitude_Nm"] == a)] for k, v in br.items()}
            am = {k: v[asym["amplitude_Nm"] == a] for k, v in asym.items()}
            sym_runs = _stable_states(
                hb, bif["freq_Hz"][changes & (bif["family"] == "symmetric") & (bif["amplitude_Nm"] == a)]
            )
            asym_runs = _stable_states(
                am, bif["freq_Hz"][changes & (bif["family"] == "asymmetric") & (bif["amplitude_Nm"] == a)]
            )
            for i in settled[st["amplitude_Nm"][settled] == a]:
                f, g, d = st["freq_Hz"][i], st[gain][i], st["deflection_max_rad"][i]
                if any(_on_a_stable_run(sym_runs, f + df, g, d) for df in (0.0, -0.01, 0.01)):
                    continue
                assert _on_a_stable_run(asym_runs, f, g, d), (name, a, f, g, d)
                on_asymmetric += 1
    assert on_asymmetric > 50  # the paper's actuator settles on asymmetric orbits between its symmetry-breaking points


def test_the_guaranteed_bandwidth_holds_over_every_family_of_the_paper_actuator(reference):
    # bandwidth.csv: at every amplitude the guaranteed bandwidth stands over the asymmetric and
    # subharmonic families too (their stable states under it transmit at least 0 dB), and REPORT.md says so
    bw = read_columns(reference / "results" / "bandwidth.csv")
    hb = bw["method"] == "multiharmonic"
    assert set(bw["every_family_status"][hb]) == {"holds"} and set(bw["every_family_status"][~hb]) == {"not_applicable"}
    np.testing.assert_array_equal(bw["every_family_Hz"][hb], bw["guaranteed_Hz"][hb])
    for name in ("asymmetric.csv", "subharmonics.csv"):
        c = read_columns(reference / "results" / name)
        for a, g in zip(bw["amplitude_Nm"][hb], bw["guaranteed_Hz"][hb]):
            on = (c["amplitude_Nm"] == a) & (c["stable"] == "true") & (c["freq_Hz"] <= g)
            assert np.all(c["gain_dB"][on] >= 0), (name, a)
    assert (
        "the guaranteed bandwidth holds at 8 of them and is lowered at 0"
        in (reference / "paper_figs" / "REPORT.md").read_text()
    )


def test_a_settled_asymmetric_run_is_the_balance_at_its_frequency(reference, paper, family15):
    # the from-rest runs at +-15 N m that settle where the symmetric orbit is unstable: the full balance
    # solved at each run's frequency from the family's nearest orbit is stable, with the run's gain
    phs = read_columns(reference / "results" / "fa_phs.csv")
    p, X, omega = family15["problem"], family15["coefficients"], family15["omega"]
    f_lo, f_hi = omega[[0, -1]] / (2 * np.pi)
    runs = (
        (phs["amplitude_Nm"] == 15.0)
        & (phs["status"] == "settled")
        & (phs["freq_Hz"] > f_lo + 0.05)
        & (phs["freq_Hz"] < f_hi - 0.05)
    )
    assert runs.sum() >= 10
    for f, gain, d in zip(phs["freq_Hz"][runs], phs["gain_steady_dB"][runs], phs["deflection_max_rad"][runs]):
        i = int(np.argmin(np.abs(omega - 2 * np.pi * f)))
        x = harmonic_balance.solve_fixed_frequency(p, X[i], 2 * np.pi * f)
        assert abs(orbit_families.mean_deflection(x)[0]) > 1e-3 * d  # asymmetric, not the symmetric orbit
        assert np.abs(floquet.floquet_multipliers(p, x[None], np.array([2 * np.pi * f]))).max() < 1, f
        assert 20 * np.log10(orbit_measures.gain_rms(p, x[None])[0]) == pytest.approx(gain, abs=5e-3), f
        assert orbit_measures.deflection_amplitude(p, x[None])[0] == pytest.approx(d, rel=1e-3), f


# -- period doubling: the 1:2 families (a survey actuator's) ------------------

DOUBLING_ACTUATOR = 2  # tests/data/actuator_space.csv's a02: its asymmetric family at 40 N m doubles its period
DOUBLING_AMPLITUDE = 40.0


@pytest.fixture(scope="module")
def doubling(tmp_path_factory):
    """(params, the asymmetric family that doubles its period, the 1:2 family born at its first doubling, the doublings)."""
    pa = survey_params(DOUBLING_ACTUATOR, tmp_path_factory.mktemp("doubling"))
    # around the family
    pa = replace(pa, experiment=replace(pa.experiment, sweep_freq_min_Hz=12.5, sweep_freq_max_Hz=23.0))
    _, _, orbits = steady_state_branches.multiharmonic_rows(pa, DOUBLING_AMPLITUDE)
    sb = [orbit_families.from_record(pa, r) for r in orbits["bifurcation_points"] if r["kind"] == "symmetry_breaking"]
    omega_range = (2 * np.pi * 12.5, 2 * np.pi * 23.0)
    (_, asym), *_ = bs.from_points(sb, "symmetry_breaking", omega_range, pa.nsee.peak_deflection)
    doublings = [
        orbit_families.from_record(pa, r)
        for r in orbit_families.records(asym, orbit_families.columns(asym))
        if r["kind"] == "period_doubling"
    ]
    (_, sub), *_ = bs.from_points(doublings, "period_doubling", omega_range, pa.nsee.peak_deflection)
    return pa, asym, sub, doublings


def test_a_doubled_orbit_solves_the_balance_at_half_the_frequency(breaking):
    # embedded at omega / 2 (order k -> 2k, the input at order 2), the paper's symmetric orbit has the
    # residual of the symmetric balance at the even orders and none at the odd ones
    problem, x, omega = breaking[0]
    x = x * 1.01
    full, z, Omega = bs.embed_doubled(problem, x, omega)
    assert Omega == omega / 2 and full.forcing_order == 2 and not full.symmetric
    R = harmonic_balance.residual(full, z, Omega)[0]
    R_sym = harmonic_balance.residual(problem, x, omega)[0]
    at = 2 * (2 * problem.orders)
    scale = np.abs(R_sym).max()
    assert np.abs(R[at] - R_sym[0::2]).max() <= 1e-10 * scale and np.abs(R[at + 1] - R_sym[1::2]).max() <= 1e-10 * scale
    assert np.abs(bs.part(full, R, 1)).max() <= 1e-12 * scale


def test_the_one_two_family_is_born_and_ends_at_period_doublings(doubling):
    # two doublings on the asymmetric family; the 1:2 family leaves the first along an odd null vector
    # of the balance at omega / 2 and ends on the second, every point balanced to its tolerances
    pa, asym, sub, doublings = doubling
    assert len(doublings) == 2
    assert sub["end"] == "rejoined" and sub["partner"] == 0
    assert sub["rejoin_gap"] <= bs.REJOIN_RTOL * doublings[1][2] / 2
    assert sub["null_ratio"] < 1e-6
    cols = orbit_families.columns(sub)
    assert set(cols["status"]) == {"ok"}
    f = cols["freq_Hz"]
    assert f[0] == pytest.approx(2 * doublings[0][2] / (2 * np.pi) / 2, rel=1e-12) and f[-1] == pytest.approx(
        doublings[1][2] / (2 * np.pi), rel=1e-12
    )
    middle = len(f) // 2
    # a 1:2 orbit
    assert np.linalg.norm(bs.part(sub["problem"], sub["coefficients"][middle], 1)) > 1e-3 * sub["problem"].x_ref


def test_a_one_two_orbit_closes_after_two_periods_with_its_multipliers(doubling):
    # shooting over two input periods (DOP853, rtol 1e-11): the balance's 1:2 orbit closes, its multipliers agree
    pa, _, sub, _ = doubling
    p, X, Omega = sub["problem"], sub["coefficients"], sub["omega"]
    i = X.shape[0] // 2
    theta0, v0 = (float(c[0]) for c in orbit_measures.initial_state(p, X[i : i + 1], Omega[i]))
    M, end = shooting.monodromy(pa.nsee, p.J, p.D, p.A_tau, 2 * Omega[i], theta0, v0, periods=2)
    size = orbit_measures.deflection_amplitude(p, X[i : i + 1])[0]
    assert np.hypot(end[0] - theta0, (end[1] - v0) / Omega[i]) <= 1e-7 * size
    mu_hb = np.sort_complex(floquet.floquet_multipliers(p, X[i : i + 1], Omega[i : i + 1])[0])
    assert np.abs(mu_hb - np.sort_complex(np.linalg.eigvals(M).astype(complex))).max() <= 1e-5


def test_a_run_from_rest_settles_on_the_one_two_family(doubling):
    # the survey's from-rest run at 15.7 Hz repeats after two input periods: the 1:2 family's balance
    # at that frequency, from its nearest stable orbit, is stable, with the run's gain and deflection
    pa, _, sub, _ = doubling
    exp = pa.experiment
    f = 15.7
    run = simulate(
        pa.nsee,
        pa.actuator,
        np.array([DOUBLING_AMPLITUDE]),
        np.array([2 * np.pi * f]),
        None,
        exp.settle_rtol,
        exp.settle_max_time_s,
        physical=True,
    )
    assert run.steady_periods[0] == 2
    p, X, Omega = sub["problem"], sub["coefficients"], sub["omega"]
    stable = np.flatnonzero(orbit_families.columns(sub)["stable"] == "true")
    i = stable[np.argmin(np.abs(2 * Omega[stable] / (2 * np.pi) - f))]
    x = harmonic_balance.solve_fixed_frequency(p, X[i], np.pi * f)
    assert np.abs(floquet.floquet_multipliers(p, x[None], np.array([np.pi * f]))).max() < 1
    assert 20 * np.log10(orbit_measures.gain_rms(p, x[None])[0]) == pytest.approx(
        20 * np.log10(run.gain_steady[0]), abs=5e-3
    )
