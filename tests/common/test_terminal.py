"""Human output: rounding and whole tables on a pipe."""

from l2e.common.terminal import PIPED_WIDTH, console, human


def test_human_rounds_floats_and_names_missing_values():
    assert human(11.010000000000002) == "11.01"
    assert human(None) == "-" and human(float("nan")) == "-"
    assert human([0.123456, 2]) == "[0.1235, 2]" and human({"a": 1 / 3}) == "{a: 0.3333}"
    assert human(True) == "True" and human(123456.0) == "1.235e+05"


def test_a_piped_console_is_wide_enough_for_whole_tables():
    assert console().width == PIPED_WIDTH  # pytest captures stdout: not a terminal
