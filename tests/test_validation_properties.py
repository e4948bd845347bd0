"""Property-based tests of parameter validation and `simulate` command-line parsing."""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analytic_model.parameters import ALLOWED_RANGE, NAMES, SPEC_BY_NAME, allowed_range_text, nominal
from compare.cli import UsageError, base_parameters, main

names = st.sampled_from(NAMES)
# numbers of every kind: NaN, infinities, zero, negative, tiny, huge
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300]),
                    st.integers(min_value=-10**6, max_value=10**6))
junk = st.text(min_size=0, max_size=12).filter(lambda s: not _is_number(s))


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def allowed(name, x):
    lower, inclusive = ALLOWED_RANGE[SPEC_BY_NAME[name].kind]
    return math.isfinite(x) and (x > lower or (inclusive and x == lower))


@given(names, numbers)
def test_numbers_are_accepted_exactly_when_in_range(name, value):
    x = float(value)
    try:
        p = nominal().replace({name: value})
    except ValueError as exc:
        assert not allowed(name, x)
        message = str(exc)
        assert repr(name) in message and allowed_range_text(name) in message
    else:
        assert allowed(name, x) and p[name] == x


@given(names, junk)
def test_non_numeric_strings_are_rejected_naming_the_parameter(name, text):
    try:
        nominal().replace({name: text})
    except ValueError as exc:
        assert repr(name) in str(exc) and allowed_range_text(name) in str(exc)
    else:
        raise AssertionError(f"{text!r} accepted for {name}")


@given(st.text(min_size=1, max_size=10).filter(lambda s: s not in SPEC_BY_NAME), numbers)
def test_unknown_names_are_rejected_by_name(name, value):
    try:
        nominal().replace({name: value})
    except ValueError as exc:
        assert "unknown parameter" in str(exc) and repr(name) in str(exc)
    else:
        raise AssertionError(f"unknown {name!r} accepted")


@given(names, st.one_of(numbers.map(repr), junk))
def test_set_option_parsing(name, text):
    try:
        p = base_parameters(None, [f"{name}={text}"])
    except UsageError as exc:
        assert repr(name) in str(exc)
    else:
        assert allowed(name, float(text)) and p[name] == float(text)


@given(names, numbers, numbers)
def test_duplicated_set_is_rejected(name, first, second):
    try:
        base_parameters(None, [f"{name}={first!r}", f"{name}={second!r}"])
    except UsageError as exc:
        assert repr(name) in str(exc)
    else:
        raise AssertionError("a duplicated --set was accepted")


@settings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names, st.one_of(numbers.map(repr), junk))
def test_cli_bad_values_exit_2_without_traceback(capsys, name, text):
    if _is_number(text) and allowed(name, float(text)):
        return  # a valid value would start a simulation; not what this property is about
    code = main(["simulate", "--set", f"{name}={text}", "--json"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert repr(name) in captured.err and "Traceback" not in captured.err
