"""The road under the wheels: a profile z(s) over distance, driven at speed v.

The front wheel is at s = v t, the rear one on the same profile at s = v t - L, so
the wheelbase delay T_d = L / v follows from the geometry, whatever the road.

Kinds (`parse_road`):
- `sine`: the spec's z(s) = A sin(2 pi s / lambda) (section 4), from the parameter
  set's A and lambda; in time u_f(t) = A sin(omega t), omega = 2 pi v / lambda.
- `iso8608:CLASS`: a random profile of ISO 8608 class A-H, displacement PSD
  Gd(n) = Gd(n0) (n / n0)**-2 (n0 = 0.1 cycles/m), generated from a seed.
- `csv:FILE`: a measured profile, columns distance_m,elevation_m.

Sampled profiles (the last two) are interpolated by a C2 cubic spline: the tire's
deflection rate needs the slope, and a kink at every sample would make the
integrators stop at every knot. The models evaluate the spline's piecewise
coefficients (`ProfileRoad.coefficients`), so both see the same road.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .constants import REAR_ROAD
from .files import decode_text, read_regular_file, write_text
from .parameters import ParameterSet

ISO8608_N0 = 0.1  # cycles/m, the reference spatial frequency
# Gd(n0) of each class at its geometric mean, m^3 (= m^2 per cycle/m): A 16e-6, x4 per class
ISO8608_GD0 = {c: 16e-6 * 4.0 ** i for i, c in enumerate("ABCDEFGH")}
# Spatial band of the generated profiles, cycles/m: wavelengths 100 m down to 0.25 m. The
# tires filter shorter waves (contact patch ~0.2 m); longer ones are slope, not roughness.
ISO8608_BAND = (0.01, 4.0)
SAMPLE_SPACING = 0.05  # m, of generated and written profiles
ROAD_LEAD = 20.0  # m of generated road behind s = 0, where the rear wheel starts (s = -L)
ISO8608_SAMPLES = 2**16  # a generated profile spans 3276.8 m: 50 s at up to 234 km/h
ISO8608_RAMP = 20.0  # m after s = 0 over which a generated road rises from level ground
MAX_PROFILE_BYTES = 200 * 2**20  # a measured profile larger than this is refused


@dataclass(frozen=True)
class SineRoad:
    """z(s) = A sin(2 pi s / lambda), the spec's road (section 4)."""

    A: float  # m
    wavelength: float  # m
    kind = "sine"

    def elevation(self, s):
        return self.A * np.sin(2.0 * math.pi * np.asarray(s, dtype=float) / self.wavelength)

    def slope(self, s):
        """dz/ds."""
        k = 2.0 * math.pi / self.wavelength
        return self.A * k * np.cos(k * np.asarray(s, dtype=float))

    def describe(self) -> dict:
        return {"kind": self.kind, "A": self.A, "lambda": self.wavelength}


@dataclass(frozen=True, eq=False)
class ProfileRoad:
    """A sampled profile z(s_k) at s_k = start + k * spacing, C2-cubic interpolated.

    Outside the samples the road is flat at the end values (a wheel that starts
    before the profile, the rear one at s = -L, stands on its first elevation).
    """

    start: float  # m
    spacing: float  # m
    z: np.ndarray  # m
    source: str = ""  # where it came from, for the provenance
    coefficients: np.ndarray = field(init=False, repr=False)  # (n-1, 4): z = c0 + c1 x + ...
    kind = "profile"

    def __post_init__(self):
        from scipy.interpolate import CubicSpline

        z = np.asarray(self.z, dtype=float)
        if z.ndim != 1 or z.size < 4 or not np.all(np.isfinite(z)):
            raise ValueError("a road profile needs at least 4 finite elevations")
        if not (math.isfinite(self.spacing) and self.spacing > 0):
            raise ValueError(f"road profile spacing {self.spacing!r} must be finite and > 0 (m)")
        spline = CubicSpline(self.start + self.spacing * np.arange(z.size), z, bc_type="natural")
        # scipy's c[k, i] multiplies x**(3-k): reorder to ascending powers per interval
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "coefficients", np.ascontiguousarray(spline.c[::-1].T))

    @property
    def end(self) -> float:
        return self.start + self.spacing * (self.z.size - 1)

    def _locate(self, s):
        s = np.clip(np.asarray(s, dtype=float), self.start, self.end)
        i = np.minimum(((s - self.start) / self.spacing).astype(int), self.z.size - 2)
        return i, s - (self.start + i * self.spacing)

    def elevation(self, s):
        i, x = self._locate(s)
        c = self.coefficients[i]
        return c[..., 0] + x * (c[..., 1] + x * (c[..., 2] + x * c[..., 3]))

    def slope(self, s):
        i, x = self._locate(s)
        c = self.coefficients[i]
        inside = (np.asarray(s) >= self.start) & (np.asarray(s) <= self.end)
        return np.where(inside, c[..., 1] + x * (2.0 * c[..., 2] + 3.0 * x * c[..., 3]), 0.0)

    def describe(self) -> dict:
        return {"kind": self.kind, "source": self.source, "start_m": self.start,
                "spacing_m": self.spacing, "samples": int(self.z.size)}

    def to_csv(self, path: str | Path, spacing: float = SAMPLE_SPACING) -> None:
        """Write the profile as distance_m,elevation_m at uniform `spacing` (m)."""
        n = int(math.floor((self.end - self.start) / spacing + 1e-9)) + 1
        s = self.start + spacing * np.arange(n)
        write_profile_csv(path, s, self.elevation(s))


def write_profile_csv(path: str | Path, distance: np.ndarray, elevation: np.ndarray) -> None:
    """Write a profile as distance_m,elevation_m, atomically (a full disk leaves the previous
    file whole; firetruck_core.files)."""
    out = io.StringIO()
    rows = csv.writer(out, lineterminator="\n")
    rows.writerow(["distance_m", "elevation_m"])
    rows.writerows(zip(map(repr, map(float, distance)), map(repr, map(float, elevation))))
    write_text(path, out.getvalue())


def read_profile_csv(path: str | Path) -> ProfileRoad:
    """A measured profile: a CSV with the header distance_m,elevation_m and uniform spacing.

    The file must end with a newline, as this tool writes it: a last line without one is a
    truncated file (a copy or a write cut short), refused rather than read as a shorter road.
    """
    return _read_profile(path)[0]


def _read_profile(path: str | Path) -> tuple[ProfileRoad, str]:
    """The profile and the SHA-256 of the file's bytes (what a study records of it)."""
    path = Path(path)
    name = f"road profile {str(path)!r}"
    try:
        data = read_regular_file(path, MAX_PROFILE_BYTES)
        text = decode_text(data, path)
    except ValueError as exc:
        message = str(exc).replace(f"cannot read {str(path)!r}", f"cannot read {name}")
        raise ValueError(message if message.startswith("cannot read") else f"{name}: {message}"
                         ) from None
    if text and not text.endswith("\n"):
        raise ValueError(f"{name}: the last line does not end with a newline (a truncated "
                         "file?); end the file with a newline")
    rows = list(csv.reader(text.splitlines()))
    if not rows or [c.strip() for c in rows[0]] != ["distance_m", "elevation_m"]:
        raise ValueError(f"{name}: the first line must be the header distance_m,elevation_m")
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            a, b = (float(x) for x in row)
        except ValueError:
            raise ValueError(f"{name}, line {line}: every row must hold two numbers, "
                             "distance_m,elevation_m") from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ValueError(f"{name}, line {line}: {','.join(row)} is not finite")
        values.append((a, b))
    data_ = np.array(values, dtype=float).reshape(-1, 2)
    if data_.shape[0] < 4:
        raise ValueError(f"{name}: needs at least 4 rows, has {data_.shape[0]}")
    steps = np.diff(data_[:, 0])
    spacing = float(np.mean(steps))
    if spacing <= 0 or np.max(np.abs(steps - spacing)) > 1e-6 * max(spacing, 1.0):
        raise ValueError(f"{name}: distance_m must increase in uniform steps "
                         f"(found steps from {steps.min():g} to {steps.max():g} m)")
    profile = ProfileRoad(float(data_[0, 0]), spacing, data_[:, 1], source=f"csv:{path}")
    return profile, hashlib.sha256(data).hexdigest()


def iso8608(road_class: str, seed: int, band: tuple[float, float] = ISO8608_BAND) -> ProfileRoad:
    """A random ISO 8608 profile of `road_class` over ISO8608_SPAN from s = -ROAD_LEAD.

    Harmonic superposition on the FFT grid of the span (frequency step 1 / span):
    amplitude sqrt(2 Gd(n_k) dn) per harmonic inside `band`, phases uniform from the
    seed, so the one-sided PSD of the profile is Gd(n) = Gd(n0) (n / n0)**-2 there.
    The span is fixed, so a seed gives the same road whatever the speed or wheelbase
    of the run that drives on it (a sweep over v or a does not change the road). The
    road is level (z = 0) up to s = 0 and rises to its full roughness over ISO8608_RAMP
    (a half-cosine), so the truck starts at rest on level ground, as on the sine road.
    """
    road_class = road_class.strip().upper()
    if road_class not in ISO8608_GD0:
        raise ValueError(f"ISO 8608 road class {road_class!r}: choose one of A-H")
    low, high = band
    if not 0 < low < high <= 0.5 / SAMPLE_SPACING:
        raise ValueError(f"ISO 8608 band {band!r}: need 0 < low < high <= "
                         f"{0.5 / SAMPLE_SPACING:g} cycles/m (the sampling's Nyquist limit)")
    n_fft = ISO8608_SAMPLES
    dn = 1.0 / (n_fft * SAMPLE_SPACING)
    n = np.arange(n_fft // 2 + 1) * dn
    inside = (n >= low) & (n <= high)
    gd = np.zeros_like(n)
    gd[inside] = ISO8608_GD0[road_class] * (n[inside] / ISO8608_N0) ** -2.0
    amplitude = np.sqrt(2.0 * gd * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n.size)
    # z_j = sum_k amplitude_k cos(2 pi n_k s_j + phase_k), by an inverse real FFT
    z = np.fft.irfft(0.5 * n_fft * amplitude * np.exp(1j * phase), n_fft)
    s = -ROAD_LEAD + SAMPLE_SPACING * np.arange(n_fft)
    z *= 0.5 - 0.5 * np.cos(math.pi * np.clip(s / ISO8608_RAMP, 0.0, 1.0))
    return ProfileRoad(-ROAD_LEAD, SAMPLE_SPACING, z,
                       source=f"iso8608:{road_class} seed {seed} band {low:g}-{high:g} cycles/m")


# What a run's reason says when its input file changed under it: such a failed run is not
# a result of the study (a store reruns it once the file is restored).
CHANGED_INPUT = "has changed since this road was read"


@dataclass(frozen=True)
class RoadSpec:
    """A road named on the command line: "sine", "iso8608:C" or "csv:FILE" (with a seed)."""

    kind: str = "sine"
    road_class: str = ""
    path: str = ""
    seed: int = 0
    digest: str = ""  # csv: SHA-256 of the file's content, so a study records what it ran on

    @property
    def uses_sine_parameters(self) -> bool:
        """A and lambda are parameters of the sine road only."""
        return self.kind == "sine"

    def road(self, p: ParameterSet) -> SineRoad | ProfileRoad:
        """The road for parameter set `p` (A and lambda are the sine's)."""
        if self.kind == "sine":
            return SineRoad(p.A, p["lambda"])
        if self.kind == "iso8608":
            return _iso8608_cached(self.road_class, self.seed)
        profile, digest = _csv_cached(self.path, *_file_signature(self.path))
        if self.digest and digest != self.digest:
            raise ValueError(f"road file {self.path} {CHANGED_INPUT} "
                             f"(content SHA-256 {digest[:12]}..., recorded "
                             f"{self.digest[:12]}...)")
        return profile

    def record(self) -> dict:
        """What a result's provenance records of the road: its text and seed, and for a
        CSV profile the SHA-256 of the file's content (a study is what it ran on).

        Returns
        -------
        dict
            ``{"road", "road_seed"}`` and, for a CSV road, ``"road_digest"``.

        Example
        -------
        >>> RoadSpec("iso8608", road_class="C", seed=2).record()
        {'road': 'iso8608:C', 'road_seed': 2}
        """
        return {"road": self.text(), "road_seed": self.seed,
                **({"road_digest": self.digest} if self.digest else {})}

    def text(self) -> str:
        return {"sine": "sine", "iso8608": f"iso8608:{self.road_class}",
                "csv": f"csv:{self.path}"}[self.kind]


@functools.lru_cache(maxsize=8)
def _iso8608_cached(road_class: str, seed: int) -> ProfileRoad:
    return iso8608(road_class, seed)  # ~10 ms: once per process and road, not per run


def _file_signature(path: str) -> tuple:
    try:
        info = os.stat(path)
    except OSError:
        return (None, None)
    return (info.st_mtime_ns, info.st_size)


@functools.lru_cache(maxsize=8)
def _csv_cached(path: str, mtime_ns, size) -> tuple[ProfileRoad, str]:  # re-read on a change
    return _read_profile(path)


def parse_road(text: str, seed: int = 0) -> RoadSpec:
    """'sine' | 'iso8608:CLASS' | 'csv:FILE' -> RoadSpec, or ValueError naming what is wrong."""
    kind, _, arg = text.partition(":")
    kind = kind.strip().lower()
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"road seed {seed!r} must be a whole number >= 0")
    if kind == "sine" and not arg:
        return RoadSpec("sine", seed=seed)
    if kind == "iso8608" and arg.strip().upper() in ISO8608_GD0:
        return RoadSpec("iso8608", road_class=arg.strip().upper(), seed=seed)
    if kind == "csv" and arg:
        _, digest = _read_profile(arg)  # refuse a bad file now, not in the middle of a study
        return RoadSpec("csv", path=str(Path(arg).resolve()), seed=seed, digest=digest)
    raise ValueError(f"road {text!r}: expected sine, iso8608:CLASS (CLASS one of A-H) or "
                     "csv:FILE (columns distance_m,elevation_m)")


@dataclass(frozen=True)
class Drive:
    """The truck driving over a road: what the two tires see as functions of time."""

    road: SineRoad | ProfileRoad
    speed: float  # m/s
    wheelbase: float  # m
    rear_road: str = "as-written"

    def __post_init__(self):
        if self.rear_road not in REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of {', '.join(REAR_ROAD)}")

    @classmethod
    def of(cls, p: ParameterSet, rear_road: str = "as-written",
           road: SineRoad | ProfileRoad | None = None) -> "Drive":
        """The parameter set's truck at its speed on `road` (default the spec's sine)."""
        return cls(road if road is not None else SineRoad(p.A, p["lambda"]), p.v_ms, p.L,
                   rear_road)

    def check_covers(self, t_end: float) -> None:
        """ValueError unless the profile holds both wheels' paths over [0, t_end] s."""
        if isinstance(self.road, SineRoad):
            return
        low, high = -self.wheelbase, self.speed * t_end
        if self.road.start > low + 1e-9 or self.road.end < high - 1e-9:
            raise ValueError(
                f"the road profile covers s = {self.road.start:g}..{self.road.end:g} m; this "
                f"run needs {low:g}..{high:g} m (rear wheel at -L, front wheel at v t_end)")

    @property
    def omega(self) -> float:
        """Angular frequency of the sine road in time, 2 pi v / lambda (rad/s)."""
        if not isinstance(self.road, SineRoad):
            raise ValueError("omega is a property of the sine road only")
        return 2.0 * math.pi * self.speed / self.road.wavelength

    @property
    def delay(self) -> float:
        """T_d = L / v: the rear wheel reaches a point of the road this much later (s)."""
        return self.wheelbase / self.speed

    def front(self, t):
        """(u_f, u_f') at times t."""
        s = self.speed * np.asarray(t, dtype=float)
        return self.road.elevation(s), self.speed * self.road.slope(s)

    def rear(self, t):
        """(u_r, u_r') at times t; zero before T_d with rear_road = "zero-before-delay"."""
        t = np.asarray(t, dtype=float)
        s = self.speed * t - self.wheelbase
        u, du = self.road.elevation(s), self.speed * self.road.slope(s)
        if self.rear_road == "zero-before-delay":
            on = t >= self.delay
            u, du = np.where(on, u, 0.0), np.where(on, du, 0.0)
        return u, du
