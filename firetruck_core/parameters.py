"""The parameter set of the fire-truck half-vehicle model.

One validated, immutable type shared by both models and the engine: the 20 vehicle parameters
of the paper's Table 1 and the 3 road parameters (spec sections 6 and 9), named
as in the spec. Speed `v` is in km/h at every interface; the models convert it
to m/s at their boundary (`ParameterSet.v_ms`).

Sets load from and save to TOML; the shipped named sets live in
`firetruck_core/parameter_sets/`.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

KMH_TO_MS = 1.0 / 3.6


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    meaning: str
    unit: str
    kind: str  # one of ALLOWED_RANGE's keys


# The allowed range per kind of parameter: (lower bound, bound included?).
ALLOWED_RANGE: dict[str, tuple[float, bool]] = {
    "mass": (0.0, False),
    "inertia": (0.0, False),
    "stiffness": (0.0, False),
    "damping": (0.0, True),
    "length": (0.0, False),
    "exponent": (0.0, False),
    "amplitude": (0.0, True),
    "wavelength": (0.0, False),
    "speed": (0.0, False),
}

# In the order of the paper's Table 2 (the default sweep order).
SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec("m", "superstructure mass", "kg", "mass"),
    ParameterSpec("m_f", "front axle mass", "kg", "mass"),
    ParameterSpec("m_r", "rear axle mass", "kg", "mass"),
    ParameterSpec("J", "superstructure pitch inertia", "kg m^2", "inertia"),
    ParameterSpec("k_fs", "front suspension spring coefficient", "N/m^s_fs", "stiffness"),
    ParameterSpec("k_rs", "rear suspension spring coefficient", "N/m^s_rs", "stiffness"),
    ParameterSpec("k_ft", "front tire spring coefficient", "N/m^s_ft", "stiffness"),
    ParameterSpec("k_rt", "rear tire spring coefficient", "N/m^s_rt", "stiffness"),
    ParameterSpec("c_fs", "front shock absorber coefficient", "N/(m/s)^d_fs", "damping"),
    ParameterSpec("c_rs", "rear shock absorber coefficient", "N/(m/s)^d_rs", "damping"),
    ParameterSpec("c_ft", "front tire damping", "N s/m", "damping"),
    ParameterSpec("c_rt", "rear tire damping", "N s/m", "damping"),
    ParameterSpec("a", "front axle to centre of mass", "m", "length"),
    ParameterSpec("b", "rear axle to centre of mass", "m", "length"),
    ParameterSpec("s_fs", "front spring exponent", "-", "exponent"),
    ParameterSpec("s_rs", "rear spring exponent", "-", "exponent"),
    ParameterSpec("d_fs", "front damper exponent", "-", "exponent"),
    ParameterSpec("d_rs", "rear damper exponent", "-", "exponent"),
    ParameterSpec("s_ft", "front tire exponent", "-", "exponent"),
    ParameterSpec("s_rt", "rear tire exponent", "-", "exponent"),
    ParameterSpec("lambda", "road wavelength", "m", "wavelength"),
    ParameterSpec("v", "vehicle speed", "km/h", "speed"),
    ParameterSpec("A", "road amplitude", "m", "amplitude"),
)

NAMES: tuple[str, ...] = tuple(s.name for s in SPECS)
SPEC_BY_NAME: dict[str, ParameterSpec] = {s.name: s for s in SPECS}
VEHICLE_NAMES: tuple[str, ...] = NAMES[:20]
ROAD_NAMES: tuple[str, ...] = ("A", "lambda", "v")
EXPONENT_NAMES: tuple[str, ...] = tuple(s.name for s in SPECS if s.kind == "exponent")


def allowed_range_text(name: str) -> str:
    """Human-readable allowed range of parameter `name`, e.g. 'finite and > 0'."""
    lower, inclusive = ALLOWED_RANGE[SPEC_BY_NAME[name].kind]
    return f"finite and {'>=' if inclusive else '>'} {lower:g}"


def validate_value(name: str, value: object) -> float:
    """Return `value` as a float, or raise ValueError naming the parameter and its range."""
    if name not in SPEC_BY_NAME:
        raise ValueError(f"unknown parameter {name!r}; known parameters: {', '.join(NAMES)}")
    spec = SPEC_BY_NAME[name]
    if isinstance(value, bool):
        raise ValueError(f"parameter {name!r} = {value!r} is not a number; "
                         f"allowed range: {allowed_range_text(name)} ({spec.unit})")
    try:
        x = float(value)  # accepts numbers and numeric strings
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name!r} = {value!r} is not a number; "
                         f"allowed range: {allowed_range_text(name)} ({spec.unit})") from None
    lower, inclusive = ALLOWED_RANGE[spec.kind]
    if not math.isfinite(x) or x < lower or (x == lower and not inclusive):
        raise ValueError(f"parameter {name!r} = {x!r} is out of range: {spec.kind} "
                         f"must be {allowed_range_text(name)} ({spec.unit})")
    return x


class ParameterSet(Mapping):
    """An immutable, validated set of all 23 model parameters.

    Access by name (`p["k_fs"]`, `p["lambda"]`) or attribute (`p.k_fs`;
    `lambda` is a Python keyword, so its attribute is `p.lambda_`).
    `v` is in km/h; `p.v_ms` gives m/s.
    """

    __slots__ = ("_values", "name", "citation")

    def __init__(self, values: Mapping[str, object], *, name: str = "custom",
                 citation: str = ""):
        unknown = [k for k in values if k not in SPEC_BY_NAME]
        if unknown:
            validate_value(unknown[0], values[unknown[0]])  # raises, naming it
        missing = [n for n in NAMES if n not in values]
        if missing:
            raise ValueError(f"parameter set is missing {', '.join(missing)}")
        checked = {n: validate_value(n, values[n]) for n in NAMES}
        object.__setattr__(self, "_values", checked)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "citation", citation)

    def __setattr__(self, key, value):
        raise AttributeError("ParameterSet is immutable; use .replace(...)")

    def __reduce__(self):  # pickled by its values (for worker processes), validated again
        return _restore, (self._values, self.name, self.citation)

    # Mapping interface, in the Table 2 order
    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(NAMES)

    def __len__(self) -> int:
        return len(NAMES)

    def __getattr__(self, attr: str) -> float:
        key = "lambda" if attr == "lambda_" else attr
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(attr) from None

    def __repr__(self) -> str:
        body = ", ".join(f"{n}={self._values[n]:g}" for n in NAMES)
        return f"ParameterSet({self.name!r}: {body})"

    def __eq__(self, other) -> bool:
        return isinstance(other, ParameterSet) and self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(self._values[n] for n in NAMES))

    # Derived quantities used by both models
    @property
    def v_ms(self) -> float:
        """Vehicle speed in m/s."""
        return self._values["v"] * KMH_TO_MS

    @property
    def L(self) -> float:
        """Wheelbase a + b in m."""
        return self._values["a"] + self._values["b"]

    def replace(self, changes: Mapping[str, object] | None = None, **kw) -> "ParameterSet":
        """A new set with some values changed (validated). `lambda` via a mapping or **{"lambda": x}."""
        new = dict(self._values)
        for k, val in {**(changes or {}), **kw}.items():
            new[k] = validate_value(k, val)
        changed = new != self._values
        return ParameterSet(new, name=f"{self.name}+modified" if changed else self.name,
                            citation=self.citation)

    def to_dict(self) -> dict[str, float]:
        return {n: self._values[n] for n in NAMES}

    # TOML
    def to_toml(self) -> str:
        lines = [f"name = {_toml_str(self.name)}"]
        if self.citation:
            lines.append(f"citation = {_toml_str(self.citation)}")
        lines += ["", "[parameters]"]
        for s in SPECS:
            lines.append(f"{_toml_key(s.name)} = {self._values[s.name]!r}  # {s.unit}, {s.meaning}")
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> None:
        """Write the set as TOML to `path`, atomically (firetruck_core.files)."""
        from .files import write_text

        write_text(path, self.to_toml())

    @classmethod
    def from_toml(cls, text: str, *, base: "ParameterSet | None" = None) -> "ParameterSet":
        """Parse a TOML parameter set. With `base`, the file may give only some values."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"invalid TOML parameter file: {exc}") from None
        values = data.get("parameters")
        if not isinstance(values, dict):
            raise ValueError("TOML parameter file needs a [parameters] table")
        name = str(data.get("name", "custom"))
        citation = str(data.get("citation", ""))
        if base is not None:
            merged = base.replace(values)
            return ParameterSet(merged.to_dict(), name=name, citation=citation or base.citation)
        return cls(values, name=name, citation=citation)

    @classmethod
    def load(cls, path: str | Path, *, base: "ParameterSet | None" = None) -> "ParameterSet":
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"cannot read parameter file {str(path)!r}: {exc.strerror}") from None
        return cls.from_toml(text, base=base)


def _restore(values: dict, name: str, citation: str) -> ParameterSet:
    return ParameterSet(values, name=name, citation=citation)


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _toml_key(name: str) -> str:
    return name if name.replace("_", "").isalnum() and name.isascii() else _toml_str(name)


def available_sets() -> list[str]:
    """Names of the parameter sets shipped with the package."""
    folder = resources.files("firetruck_core.parameter_sets")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def named_set(name: str) -> ParameterSet:
    """A parameter set shipped with the package, e.g. `named_set("hajdu2019")`."""
    if name not in available_sets():
        raise ValueError(f"unknown parameter set {name!r}; available: {', '.join(available_sets())}")
    text = resources.files("firetruck_core.parameter_sets").joinpath(f"{name}.toml").read_text(
        encoding="utf-8")
    return ParameterSet.from_toml(text)


DEFAULT_SET = "hajdu2019"


def nominal() -> ParameterSet:
    """The paper's Table 1 with the spec's inferred road (A = 0.02 m, lambda = 20 m, v = 50 km/h)."""
    return named_set(DEFAULT_SET)


def as_parameter_set(params: "ParameterSet | Mapping[str, float] | None" = None) -> "ParameterSet":
    """The trucks' parameter set from a set, a mapping of changes over nominal, or None.

    Parameters
    ----------
    params : ParameterSet, mapping or None
        A whole set, changes over the nominal set (``{"k_rs": 2e5}``), or None (nominal).

    Returns
    -------
    ParameterSet
        Validated: a value outside its parameter's range is a ValueError naming it.

    Example
    -------
    >>> as_parameter_set({"m": 7000.0}).m
    7000.0
    """
    if params is None:
        return nominal()
    if isinstance(params, ParameterSet):
        return params
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a ParameterSet, a mapping of parameter names to "
                        f"values, or None; got {type(params).__name__}")
    return nominal().replace(dict(params))


# The trucks' parameters in their natural groups (a grouped global study, `gsa --groups
# truck`): the two suspensions (spring and damper coefficients), the tires, the masses and
# inertia, the geometry, the force laws' exponents, the road and speed. Every parameter is
# in one group.
GROUPS: dict[str, tuple[str, ...]] = {
    "front_suspension": ("k_fs", "c_fs"),
    "rear_suspension": ("k_rs", "c_rs"),
    "tires": ("k_ft", "k_rt", "c_ft", "c_rt"),
    "masses": ("m", "m_f", "m_r", "J"),
    "geometry": ("a", "b"),
    "exponents": ("s_fs", "s_rs", "d_fs", "d_rs", "s_ft", "s_rt"),
    "road": ("lambda", "v", "A"),
}
