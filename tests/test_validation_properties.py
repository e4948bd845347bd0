"""Property-based tests of parameter validation and `simulate` command-line parsing."""

import math

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from firetruck_core.parameters import ALLOWED_RANGE, NAMES, SPEC_BY_NAME, allowed_range_text, nominal
from compare.cli import UsageError, main
from compare.cli.options import base_parameters

# The sweep examples below (deadline=None) each build and validate a trucks' plan, tens of
# ms, more on a loaded machine: hypothesis' deadline would time the machine, not the check.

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
@example("m", "1\x1f")  # str.strip() removes \x1f (float() does not): once accepted as 1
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


# -- the sweep command's parsing: --levels, --params, --jobs, --set/--param-file --

import os
import subprocess
import sys
import tempfile

import pytest

from compare.cli import build_parser
from compare.cli.study_commands import sweep_study
from compare.engine.executors import MAX_JOBS, executor_factory
from compare.engine.plan import MAX_LEVEL_PCT

ints = st.one_of(st.integers(min_value=-5, max_value=250),
                 st.sampled_from([0, -1, MAX_LEVEL_PCT, MAX_LEVEL_PCT + 1, 10**30, -10**30]))
level_texts = st.one_of(
    st.lists(ints, min_size=1, max_size=4).map(lambda xs: ":".join(map(str, xs))),
    st.text(max_size=12),
    st.sampled_from(["1:200:1", "1:1e2", "nan:inf", "1::1", " 1 : 5 ", "1:5:0", "", ":", "1"]))


def plan_of(*argv):
    """The sweep plan of `python -m compare sweep ARGV` (parsed, validated, not run)."""
    return sweep_study(build_parser().parse_args(["sweep", "--out", "unused", *argv])).plan()


def expected_levels(text):
    parts = text.split(":")
    try:
        start, stop, *rest = (int(p) for p in parts)
    except ValueError:
        return None
    step = rest[0] if rest else 1
    if len(parts) not in (2, 3) or start < 1 or stop < start or step < 1 \
            or stop > MAX_LEVEL_PCT:
        return None
    levels = tuple(range(start, stop + 1, step))
    if levels[-1] != stop:  # STOP is always the last level
        levels += (stop,)
    return levels if len(levels) >= 2 else None


@settings(max_examples=150, deadline=None)
@given(level_texts)
def test_sweep_levels_are_accepted_exactly_when_valid(text):
    want = expected_levels(text)
    try:
        plan = plan_of("--params", "m", f"--levels={text}")
    except UsageError as exc:
        assert want is None and "levels" in str(exc)
    else:
        assert plan.levels == want


param_lists = st.lists(st.one_of(names, st.text(max_size=6)), min_size=0, max_size=5)


@settings(max_examples=150)
@given(param_lists)
def test_sweep_params_are_accepted_exactly_when_known_and_distinct(listed):
    text = ",".join(listed)
    wanted = [n.strip() for n in text.split(",") if n.strip()]
    try:
        plan = plan_of(f"--params={text}", "--levels", "99:100")
    except UsageError as exc:
        message = str(exc)
        unknown = [n for n in wanted if n not in SPEC_BY_NAME]
        twice = [n for n in wanted if wanted.count(n) > 1]
        if not wanted:
            assert "at least one" in message
        else:
            assert (unknown and f"unknown parameter {unknown[0]!r}" in message) or \
                   (twice and "listed twice" in message and repr(twice[0]) in message)
    else:
        assert list(plan.params) == wanted


@settings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.integers(min_value=-10**6, max_value=10**6),
                 st.sampled_from([0, -1, MAX_JOBS + 1, 10**20])))
def test_sweep_jobs_out_of_range_exit_2(capsys, jobs):
    if 1 <= jobs <= MAX_JOBS:
        executor_factory(jobs)  # accepted (the pool is only made when the sweep runs)
        return
    code = main(["sweep", f"--jobs={jobs}", "--quiet", "--out", "/nonexistent/never-made"])
    err = capsys.readouterr().err
    assert code == 2 and "--jobs" in err and str(MAX_JOBS) in err and err.count("\n") == 1


@settings(max_examples=150, deadline=None)
@given(names, numbers, st.sampled_from([2, 100, 200, 1000, MAX_LEVEL_PCT]))
def test_sweep_set_is_checked_up_to_the_top_level(name, value, top):
    """--set NAME=VALUE, then NAME swept up to `top` %: every level must be a valid value."""
    x = float(value)
    try:
        plan = plan_of("--set", f"{name}={value!r}", "--params", name, "--levels", f"1:{top}")
    except UsageError as exc:
        if x == 0 and allowed(name, x):  # issue #30: a base of 0 has no levels in percent
            assert f"parameter {name!r} has base value 0" in str(exc)
            return
        assert repr(name) in str(exc) and allowed_range_text(name) in str(exc)
        assert not (allowed(name, x) and allowed(name, top / 100 * x))
    else:
        assert plan.base[name] == x and allowed(name, plan.value(name, top))


toml_values = st.one_of(numbers.map(repr).map(lambda r: {"inf": "inf", "-inf": "-inf",
                                                          "nan": "nan"}.get(r, r)),
                        st.sampled_from(['"abc"', "true", "[1, 2]", '""', "1979-05-27"]))


@settings(max_examples=60, deadline=None)
@given(names, toml_values)
def test_sweep_param_file_values_are_validated(name, literal):
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(f'[parameters]\n"{name}" = {literal}\n')
    try:
        plan = plan_of("--param-file", f.name, "--params", "m", "--levels", "99:100")
    except UsageError as exc:
        assert repr(name) in str(exc)
    else:
        assert allowed(name, plan.base[name])
    finally:
        os.unlink(f.name)


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None)
@given(st.sampled_from(["--max-steps", "--max-wall-s", "--hard-wall-s", "--rtol",
                        "--rms-t-start"]),
       st.one_of(numbers.map(repr), junk))
def test_sweep_budget_options_bad_values_exit_2(capsys, option, text):
    argv = ["sweep", "--params", "m", "--levels", "99:100", "--quiet", f"{option}={text}",
            "--out", "/nonexistent/never-made"]
    try:
        plan_of(*argv[1:-2])
    except UsageError:
        pass
    else:
        return  # valid: it would run a sweep; what this property checks is rejection
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert option.lstrip("-").replace("-", "_") in err.replace("-", "_")


BAD_SWEEPS = [  # argv, what the one line must name
    (["--params", "m,bogus"], "unknown parameter 'bogus'"),
    (["--levels", "-5:3"], "--levels"),
    (["--levels", "1:1e9:1"], "levels '1:1e9:1'"),
    (["--jobs", "0"], "--jobs 0"),
    (["--set", "k_rs=nan"], "'k_rs' = nan is out of range"),
    (["--set", "A=1", "--set", "A=2"], "'A' is set twice"),
    (["--set", "k_rs=1e308"], "'k_rs' = inf is out of range"),  # 200 % of it overflows
    (["--max-wall-s", "inf"], "max_wall_s"),
    (["--max-steps", "1e99"], "--max-steps"),
    (["--hard-wall-s", "nan"], "--hard-wall-s"),
]


@pytest.mark.parametrize("argv, what", BAD_SWEEPS)
def test_bad_sweep_input_is_one_line_exit_2(tmp_path, capsys, argv, what):
    code = main(["sweep", "--quiet", "--out", str(tmp_path / "out"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ") and what in err
    assert not (tmp_path / "out").exists()


def test_bad_sweep_input_end_to_end_is_one_line_no_traceback(tmp_path):
    """Real processes, so that 'no traceback' covers everything up to the interpreter."""
    toml = tmp_path / "bad.toml"
    toml.write_text("[parameters]\nm = -1.0\n")
    cases = BAD_SWEEPS[1:6:2] + [BAD_SWEEPS[6], BAD_SWEEPS[8],
                                 (["--param-file", str(toml)], "'m' = -1.0 is out of range")]
    procs = [(subprocess.Popen([sys.executable, "-m", "compare", "sweep", "--quiet",
                                "--out", str(tmp_path / f"out{i}"), *argv],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), what)
             for i, (argv, what) in enumerate(cases)]
    for proc, what in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 2, (what, err)
        assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
        assert err.startswith("error: ") and what in err, (what, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # no store made
