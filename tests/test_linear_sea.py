"""Sec. II-A: the linear SEA (eqs. seatf, wsat, kdes), against python-control."""

import control as ct
import numpy as np
import pytest

from pipeline.model.linear_sea_relations import (
    design_stiffness,
    design_stiffness_for_bandwidth,
    saturation_frequency,
    secant_saturation_frequency,
    transfer_function,
    zero_db_frequency,
)

J, D, K = 0.005, 0.1, 45.0


def test_transfer_function_eq_seatf():
    omega = np.logspace(0, 3, 50)
    expected = ct.tf([K], [J, D, K])(1j * omega)
    np.testing.assert_allclose(transfer_function(1j * omega, J, D, K), expected, rtol=1e-13)
    assert transfer_function(0.0, J, D, K) == 1


def test_saturation_frequency_is_natural_frequency():
    # eq. (wsat): sqrt(k/J), the undamped natural frequency of eq. (seatf)
    wn, _, _ = ct.damp(ct.tf([K], [J, D, K]), doprint=False)
    assert saturation_frequency(K, J) == pytest.approx(wn[0], rel=1e-12)


def test_design_stiffness_eq_kdes():
    omega_sat = saturation_frequency(K, J)
    assert design_stiffness_for_bandwidth(omega_sat, J) == pytest.approx(K, rel=1e-15)
    assert design_stiffness(15.0, 15.0 / K) == pytest.approx(K, rel=1e-15)


def test_paper_design_claim_secant_15hz(paper):
    # Sec. IV-A: "a saturation frequency of more than 15 Hz at +-15 Nm"
    law = paper.nsee.law("exact")
    f_sat = secant_saturation_frequency(law, paper.actuator.J_act, 15.0) / (2 * np.pi)
    assert f_sat > 15.0


def test_zero_db_frequency_of_eq_seatf():
    # |G(i w0)| = 1 exactly at w0^2 = (2 k J - D^2)/J^2; none where 2 k J <= D^2
    k = np.array([0.5, 1.0, 40.0, 400.0])
    w0 = zero_db_frequency(k, J, D)
    assert np.isnan(w0[0]) and np.isnan(w0[1])  # 2 k J = 0.005, 0.01 <= D^2 = 0.01
    np.testing.assert_allclose(np.abs(transfer_function(1j * w0[2:], J, D, k[2:])), 1.0, rtol=1e-12)
    # above it the gain is below 1, below it above 1 (the resonance lies below the crossing)
    assert np.all(np.abs(transfer_function(1j * w0[2:] * 1.01, J, D, k[2:])) < 1)
    assert np.all(np.abs(transfer_function(1j * w0[2:] * 0.99, J, D, k[2:])) > 1)
    # and python-control's own magnitude agrees at the crossing
    G = ct.tf([k[2]], [J, D, k[2]])
    assert abs(G(1j * w0[2])) == pytest.approx(1.0, rel=1e-12)
