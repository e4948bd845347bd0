"""The parameter set: names, values, validation, TOML round trip."""

import math

import pytest

from firetruck_core.parameters import (ALLOWED_RANGE, NAMES, SPEC_BY_NAME, ParameterSet,
                                       available_sets, named_set, nominal)

TABLE_1 = {"m_f": 310, "m_r": 740, "m": 7200, "J": 28600, "k_fs": 3e5, "k_rs": 4e5,
           "c_fs": 2e4, "c_rs": 4e4, "k_ft": 1e6, "k_rt": 1.8e6, "c_ft": 500, "c_rt": 1000,
           "a": 3.486, "b": 0.613, "s_fs": 1.3, "s_rs": 1.45, "d_fs": 2.2, "d_rs": 2.2,
           "s_ft": 1.1, "s_rt": 1.1}


def test_nominal_is_the_papers_table_1_with_the_inferred_road():
    p = nominal()
    assert len(p) == 23 and list(p) == list(NAMES)
    for name, value in TABLE_1.items():
        assert p[name] == value, name
    assert (p.A, p["lambda"], p.lambda_, p.v) == (0.02, 20.0, 20.0, 50.0)
    assert math.isclose(p.v_ms, 50 / 3.6)
    assert math.isclose(p.L, 3.486 + 0.613)
    assert "Hajdu" in p.citation and "inferred" in p.citation
    assert "hajdu2019" in available_sets() and named_set("hajdu2019") == p


def test_table_2_order():
    assert NAMES[:4] == ("m", "m_f", "m_r", "J") and NAMES[-3:] == ("lambda", "v", "A")


def test_toml_round_trip(tmp_path):
    p = nominal().replace(**{"k_rs": 2.5e5, "lambda": 7.5})
    path = tmp_path / "set.toml"
    p.save(path)
    q = ParameterSet.load(path)
    assert q == p and q.name == p.name and q.citation == p.citation


def test_partial_toml_over_a_base(tmp_path):
    path = tmp_path / "partial.toml"
    path.write_text('name = "soft rear"\n[parameters]\nk_rs = 150000\n')
    q = ParameterSet.load(path, base=nominal())
    assert q.k_rs == 1.5e5 and q.m == 7200 and q.name == "soft rear"
    with pytest.raises(ValueError, match="missing"):
        ParameterSet.load(path)


def test_replace_is_validated_and_immutable():
    p = nominal()
    assert p.replace(m=1000).m == 1000 and p.m == 7200
    with pytest.raises(AttributeError):
        p.m = 1
    with pytest.raises(ValueError, match="'k_fs'"):
        p.replace(k_fs=0)


# (parameter, bad value, expected range text)
BAD = [("m", 0, "> 0"), ("J", -1, "> 0"), ("k_rt", 0.0, "> 0"), ("a", -3, "> 0"),
       ("v", 0, "> 0"), ("lambda", 0, "> 0"), ("c_fs", -1e-9, ">= 0"), ("c_rt", -5, ">= 0"),
       ("s_rs", 0, "> 0"), ("d_fs", -2, "> 0"), ("A", -0.01, ">= 0"),
       ("m", math.nan, "finite"), ("k_fs", math.inf, "finite"), ("A", -math.inf, "finite"),
       ("b", "three", "finite"), ("s_ft", None, "finite"), ("m", True, "finite")]


@pytest.mark.parametrize("name,value,allowed", BAD)
def test_bad_values_name_the_parameter_value_and_range(name, value, allowed):
    with pytest.raises(ValueError) as info:
        nominal().replace({name: value})
    message = str(info.value)
    assert repr(name) in message and allowed in message
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        assert repr(float(value)) in message


def test_boundary_values_that_are_allowed():
    p = nominal().replace(A=0, c_fs=0, c_ft=0)
    assert (p.A, p.c_fs, p.c_ft) == (0, 0, 0)


def test_unknown_name_is_rejected():
    with pytest.raises(ValueError, match="unknown parameter 'k_xx'"):
        nominal().replace(k_xx=1)
    values = nominal().to_dict() | {"foo": 1.0}
    with pytest.raises(ValueError, match="unknown parameter 'foo'"):
        ParameterSet(values)


def test_every_parameter_has_a_kind_with_a_range():
    assert set(SPEC_BY_NAME) == set(NAMES)
    assert all(s.kind in ALLOWED_RANGE for s in SPEC_BY_NAME.values())


def test_invalid_toml_is_a_value_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[parameters\nm = ")
    with pytest.raises(ValueError, match="invalid TOML"):
        ParameterSet.load(path)
    with pytest.raises(ValueError, match="cannot read"):
        ParameterSet.load(tmp_path / "absent.toml")


def test_a_parameter_set_survives_pickling():
    """Worker processes receive parameter sets: the copy is equal, named and still immutable."""
    import pickle

    p = nominal().replace(k_rs=2e5)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.name == p.name and q.citation == p.citation and q.k_rs == 2e5
    with pytest.raises(AttributeError, match="immutable"):
        q.k_rs = 1.0
