"""Every public name of `compare` carries a numpydoc docstring: a summary, Parameters (where
it takes any), Returns (for a function), an Example; and its public methods a summary and
Returns (checked on the objects, as a reader's help() shows them)."""

import inspect

import pytest

import compare


def _takes_parameters(obj) -> bool:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return False
    return any(p.name not in ("self", "cls") for p in signature.parameters.values())


@pytest.mark.parametrize("name", compare.__all__)
def test_a_public_name_has_a_numpydoc_docstring(name):
    obj = getattr(compare, name)
    doc = inspect.getdoc(obj) or ""
    assert doc.split("\n", 1)[0].strip(), f"{name}: no summary line"
    assert "Example" in doc, f"{name}: no Example section"
    if _takes_parameters(obj) and not inspect.isclass(obj) or (
            inspect.isclass(obj) and _takes_parameters(obj)):
        assert "Parameters" in doc or "Attributes" in doc, f"{name}: no Parameters section"
    if inspect.isfunction(obj):
        assert "Returns" in doc, f"{name}: no Returns section"


@pytest.mark.parametrize("name", [n for n in compare.__all__
                                  if inspect.isclass(getattr(compare, n))])
def test_public_methods_say_what_they_return(name):
    cls = getattr(compare, name)
    for attr, member in inspect.getmembers(cls):
        if attr.startswith("_") or not inspect.isfunction(member):
            continue
        if member.__qualname__.split(".")[0] not in {c.__name__ for c in cls.__mro__}:
            continue
        doc = inspect.getdoc(member) or ""
        assert doc, f"{name}.{attr}: no docstring"
        assert "Returns" in doc, f"{name}.{attr}: no Returns section"
