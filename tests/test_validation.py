"""amber_opt.validation: one checker for every number, choice and flag a user gives."""
import numpy as np
import pytest

from amber_opt.validation import check_bool, check_choice, check_number


@pytest.mark.parametrize("value, kw", [
    (3, dict(lo=0, integer=True)), (np.int64(3), dict(lo=0, integer=True)), (0.5, dict(lo=0, hi=1)),
    (None, dict(allow_none=True)), (1e-9, dict(lo=0, lo_open=True)), (np.float32(2.0), dict(hi=2.0)),
])
def test_good_numbers_pass_through(value, kw):
    assert check_number("x", value, **kw) == value or value is None


@pytest.mark.parametrize("value, kw, says", [
    (-1, dict(lo=0, integer=True), "x: expected an integer >= 0, got -1"),
    (2.5, dict(integer=True), "x: expected an integer, got 2.5"),
    (np.float64(2.0), dict(integer=True), "expected an integer"),
    (0, dict(lo=0, lo_open=True, unit="s"), "x: expected a number > 0 s, got 0"),
    (True, dict(), "x: expected a number, got True"),
    (float("nan"), dict(), "got nan"),
    (float("inf"), dict(lo=0), "got inf"),
    ("3", dict(), "got '3'"),
    (None, dict(lo=1), "got None"),
    (5, dict(lo=0, hi=1), "in [0, 1]"),
    (1, dict(lo=0, hi=1, hi_open=True, allow_none=True), "in [0, 1) or None"),
])
def test_bad_numbers_are_named_with_what_was_expected(value, kw, says):
    with pytest.raises(ValueError) as e:
        check_number("x", value, **kw)
    assert says in str(e.value) and str(e.value).startswith("x: ")


def test_choices_and_flags():
    assert check_choice("power", "split", ("split", "abs")) == "split"
    with pytest.raises(ValueError, match=r"power: expected one of 'split', 'abs', got 'spilt'"):
        check_choice("power", "spilt", ("split", "abs"))
    assert check_bool("refine_x", False) is False
    with pytest.raises(ValueError, match="refine_x: expected True or False, got 1"):
        check_bool("refine_x", 1)
