"""The one input-checking module (kinoplan._validation): text, complex and non-numbers are
refused with the argument's name, never parsed or truncated (issue 10, L5)."""

import fractions
import warnings

import numpy as np
import pytest

import kinoplan as kp
from kinoplan._validation import as_array, finite_float, nonnegative_float, positive_float, positive_int, real_number


@pytest.mark.parametrize(
    "value",
    ["1.5", b"1", np.str_("2"), 1 + 0j, np.complex128(1), np.array([1 + 2j]), [1.0, "2"], [1, None], {"a": 1}],
)
def test_as_array_refuses_text_complex_and_objects(value):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way
        with pytest.raises(kp.InvalidInputError, match=r"^x: expected an array of numbers, got "):
            as_array(value, "x")


@pytest.mark.parametrize("fn", [finite_float, positive_float, nonnegative_float, real_number])
@pytest.mark.parametrize("value", ["1.5", "nan", b"2", 2j, np.complex64(1), None, [1.0], np.array(["1"])])
def test_scalars_refuse_text_and_complex(fn, value):
    with pytest.raises(kp.InvalidInputError, match=r"^v: expected "):
        fn(value, "v")


def test_real_numbers_of_any_kind_are_accepted():
    assert finite_float(np.float32(1.5), "v") == 1.5
    assert positive_float(fractions.Fraction(1, 2), "v") == 0.5
    assert as_array([1, 2.5, np.int8(3), fractions.Fraction(1, 4)], "v").tolist() == [1.0, 2.5, 3.0, 0.25]
    assert as_array(np.array([True, False]), "v").tolist() == [1.0, 0.0]


def test_positive_int_range():
    assert positive_int(5, "n", maximum=5) == 5
    with pytest.raises(kp.InvalidInputError, match=r"^n: expected an integer <= 5, got 6"):
        positive_int(6, "n", maximum=5)
    with pytest.raises(kp.InvalidInputError, match=r"^n: expected an integer >= 1"):
        positive_int("3", "n")


def test_planner_config_refuses_text_probability():
    with pytest.raises(kp.InvalidInputError, match=r"^goal_bias: expected a probability"):
        kp.PlannerConfig(goal_bias="0.1")
