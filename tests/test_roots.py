"""The shared root finders (pipeline.solvers.roots): a bracketed root that answers None instead of raising (issue 32)."""

import math

import numpy as np
import pytest

from pipeline.solvers.roots import bracketed_root


def test_bracketed_root_finds_a_closed_form_root():
    # x^3 = 2 on [0, 3]: the cube root of 2, to the tolerance asked
    assert bracketed_root(lambda x: x**3 - 2, 0.0, 3.0, 1e-15) == pytest.approx(2 ** (1 / 3), abs=4e-15)
    # either order of the bracket
    assert bracketed_root(lambda x: math.cos(x) - x, 1.0, 0.0, 1e-15) == pytest.approx(0.7390851332151607, abs=4e-15)


def test_a_gap_inside_the_bracket_is_none():
    # ends of opposite sign, but f is NaN on (0.4, 0.6): a curve that stops existing between two samples
    def f(x):
        return np.nan if 0.4 < x < 0.6 else x - 0.5 + (0.2 if x > 0.5 else -0.2)

    assert f(0.0) < 0 < f(1.0)
    assert bracketed_root(f, 0.0, 1.0, 1e-15) is None


@pytest.mark.parametrize(
    "f",
    [
        lambda x: x**2 + 1,  # one sign throughout
        lambda x: np.nan if x == 0.0 else x - 0.5,  # NaN at an end
        lambda x: np.inf if x == 1.0 else x - 0.5,  # an infinity at an end
    ],
    ids=["no_sign_change", "nan_end", "inf_end"],
)
def test_no_trustworthy_bracket_is_none(f):
    assert bracketed_root(f, 0.0, 1.0, 1e-15) is None


def test_the_ends_are_evaluated_once():
    calls = []

    def f(x):
        calls.append(x)
        return x - 0.3

    bracketed_root(f, 0.0, 1.0, 1e-15)
    assert calls.count(0.0) == 1 and calls.count(1.0) == 1
