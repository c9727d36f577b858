"""Scene files: a validated description of one simulation (TOML in ``envs/``).

Every quantity is dimensionless in the units of docs/conventions.md: lengths in L, times in tau,
viscosity in eta0, friction per length in xi_perp(eta0). Unknown keys and out-of-range values
raise :class:`SceneError` naming the key, the value and the allowed range.
"""
from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator


class SceneError(ValueError):
    """A scene value is missing, unknown or outside its allowed range."""


class _Section(BaseModel):
    """Strict: a string is not a number, 1 or "yes" is not a boolean, 30.0 is not a count; NaN and
    infinities are refused as such."""
    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True, allow_inf_nan=False)


MIN_BONDS_PER_WAVELENGTH = 4
"""The shortest wave the chain resolves: lambda >= 4 b."""


class Flagellum(_Section):
    beads: int = Field(50, ge=3, le=2000, description="number of beads N")
    amplitude: float = Field(6.28, ge=0.0, le=40.0, description="curvature amplitude Ac L")
    wavelength: float = Field(1.0, gt=0.0, le=100.0, description="wavelength lambda / L")
    c0: float = Field(0.0, ge=-5.0, le=5.0, description="mean spontaneous curvature C0 L")
    sp4: float = Field(100.0, gt=0.0, le=1e7, description="sperm number Sp^4 = L^4 xi_perp omega / kappa")
    friction_ratio: float = Field(1.81, ge=1.0, le=10.0, description="xi_perp / xi_par")
    mass: float = Field(1e-3, gt=0.0, le=0.1, description="bead mass m / (xi_perp b), in tau (verlet only)")
    stiffness: float = Field(3.18e-4, gt=0.0, le=1.0,
                             description="bending-to-bond stiffness kappa / (L k b^2)")

    @model_validator(mode="after")
    def _wave_resolved(self):
        b = 1.0 / (self.beads - 1)
        if self.wavelength < MIN_BONDS_PER_WAVELENGTH * b:
            raise ValueError(f"flagellum.wavelength = {self.wavelength}: the chain of {self.beads} beads (b = "
                             f"{b:.3g} L) does not resolve it; allowed: >= {MIN_BONDS_PER_WAVELENGTH} b = "
                             f"{MIN_BONDS_PER_WAVELENGTH * b:.3g} (or more beads)")
        return self


class ViscosityField(_Section):
    kind: Literal["uniform", "comoving", "linear", "exponential"] = "uniform"
    alpha: float = Field(0.0, ge=-100.0, le=100.0, description="relative gradient L |grad eta| / eta0")
    direction: float = Field(math.pi / 2, ge=-2 * math.pi, le=2 * math.pi,
                             description="gradient direction, radians from +x")
    floor: float = Field(0.05, gt=0.0, le=1.0, description="lowest eta / eta0 of the linear field")

    @model_validator(mode="after")
    def _comoving_positive(self):
        if self.kind == "comoving" and abs(self.alpha) >= 2.0:
            raise ValueError(f"field.alpha = {self.alpha}: the comoving field needs |alpha| < 2 "
                             "so that eta stays positive over the flagellum")
        return self


class Integrator(_Section):
    kind: Literal["verlet", "implicit"] = "implicit"
    steps_per_beat: int | None = Field(None, ge=1, le=10_000_000,
                                       description="time steps per beat (None: the integrator's default); "
                                                   "rounded up to a multiple of run.samples_per_beat")


POSITION_LIMIT = 1e6
"""|x|, |y| of a start position at most this (L): beyond it the bead spacing nears round-off."""

LOG_ETA_LIMIT = 20.0
"""|ln(eta / eta0)| at a start position at most this (eta from 2e-9 to 5e8 eta0): the range the
environments observe, and far more than any swimmer climbs in an episode."""


class Initial(_Section):
    theta: float = Field(0.0, ge=-100.0, le=100.0, description="initial polarity angle, radians")
    x: float = Field(0.0, ge=-POSITION_LIMIT, le=POSITION_LIMIT, description="initial centre of mass x, L")
    y: float = Field(0.0, ge=-POSITION_LIMIT, le=POSITION_LIMIT, description="initial centre of mass y, L")


def start_log_eta_error(field: "ViscosityField", x: float, y: float, direction: float | None = None) -> str | None:
    """Why (x, y) cannot be a start in ``field`` (|ln eta| above LOG_ETA_LIMIT), or None;
    ``direction`` (rad) replaces the field's own gradient direction."""
    if field.kind != "exponential":   # uniform and comoving: eta0 at the centre; linear: floor .. 1 + 1e8
        return None
    d = field.direction if direction is None else direction
    log_eta = field.alpha * (x * math.cos(d) + y * math.sin(d))
    if abs(log_eta) <= LOG_ETA_LIMIT:
        return None
    return (f"start (x, y) = ({x:g}, {y:g}): ln(eta/eta0) = {log_eta:.4g} there, outside the supported "
            f"range [-{LOG_ETA_LIMIT:g}, {LOG_ETA_LIMIT:g}] (start nearer the origin, or a smaller field.alpha)")


class Run(_Section):
    beats: int = Field(12, ge=1, le=10_000_000, description="beats to simulate")
    transient: int = Field(2, ge=0, le=10_000_000, description="beats left out of fits")
    samples_per_beat: int = Field(32, ge=4, le=4096, description="recorded samples per beat")

    @model_validator(mode="after")
    def _enough_beats(self):
        if self.beats < self.transient + 1:
            raise ValueError(f"run.beats = {self.beats}: must exceed run.transient = {self.transient}")
        return self


class Env(_Section):
    """Keys read only by the Gymnasium environments."""
    c0_max: float = Field(0.3, gt=0.0, le=5.0, description="C0 L applied at action = +1")
    max_beats: int = Field(200, ge=1, le=1_000_000, description="beats before truncation")
    target_eta: float | None = Field(None, gt=0.0, description="eta / eta0 that terminates the episode")
    random_direction: bool = False
    random_theta: bool = True
    sensing_noise: float = Field(0.0, ge=0.0, le=5.0, description="std of ln-normal noise on observed eta")


class Scene(_Section):
    description: str = ""
    flagellum: Flagellum = Field(default_factory=Flagellum)
    field: ViscosityField = Field(default_factory=ViscosityField)
    integrator: Integrator = Field(default_factory=Integrator)
    initial: Initial = Field(default_factory=Initial)
    run: Run = Field(default_factory=Run)
    env: Env = Field(default_factory=Env)

    @model_validator(mode="after")
    def _start_in_range(self):
        error = start_log_eta_error(self.field, self.initial.x, self.initial.y)
        if error:
            raise ValueError(f"initial.x, initial.y: {error}")
        return self

    def with_overrides(self, overrides: dict[str, Any] | list[str] | None) -> "Scene":
        """Return a copy with ``section.key`` overrides (dict, or ``section.key=value`` strings)."""
        data = self.model_dump()
        for dotted, value in _parse_overrides(overrides).items():
            section, _, key = dotted.partition(".")
            if not key or section not in data or not isinstance(data[section], dict):
                raise SceneError(f"override {dotted!r}: expected section.key with section in "
                                 f"{sorted(k for k, v in data.items() if isinstance(v, dict))}")
            data[section][key] = value
        return validate_scene(data)


def _parse_overrides(overrides) -> dict[str, Any]:
    """A dict as it is; ``section.key=value`` strings (one string, or a list) parsed as TOML values."""
    if not overrides:
        return {}
    if isinstance(overrides, dict):
        return dict(overrides)
    if isinstance(overrides, str):
        overrides = [overrides]
    if not all(isinstance(item, str) for item in overrides):
        raise SceneError(f"overrides = {overrides!r}: expected a dict or 'section.key=value' strings")
    parsed = {}
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep:
            raise SceneError(f"override {item!r}: expected section.key=value")
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
        parsed[key.strip()] = value
    return parsed


def _format_error(err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        ctx = e.get("ctx", {})
        if e["type"] == "extra_forbidden":
            lines.append(f"unknown key {loc!r} = {e['input']!r}")
            continue
        bounds = {"ge": ">=", "gt": ">", "le": "<=", "lt": "<"}
        allowed = " and ".join(f"{op} {ctx[name]}" for name, op in bounds.items() if name in ctx)
        msg = e["msg"].removeprefix("Value error, ")
        where = f"{loc} = {e['input']!r}" if loc and not isinstance(e["input"], dict) else ""
        lines.append((f"{where}: {msg}" if where else msg) + (f" (allowed: {allowed})" if allowed and allowed not in msg else ""))
    return "invalid scene: " + "; ".join(lines)


def _plain(value):
    """numpy scalars as Python numbers (strict validation refuses np.int64 as an int)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if hasattr(value, "item") and getattr(value, "shape", None) == ():
        return value.item()
    return value


def validate_scene(data: dict[str, Any]) -> Scene:
    """Validate a plain dict (as read from TOML) into a :class:`Scene`."""
    try:
        return Scene.model_validate(_plain(data))
    except ValidationError as err:
        raise SceneError(_format_error(err)) from None


def scene_dir() -> Path:
    """The shipped scenes: the installed ``viscogym.envs_data`` package (``envs/`` mapped into the
    wheel), or the repository's ``envs/`` when the package is imported from a source checkout."""
    try:
        return Path(str(resources.files("viscogym.envs_data")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "envs"


def scene_path(name: str | Path) -> Path:
    """Resolve a scene: a file path, or the name of a scene shipped in ``envs/`` (with or without .toml)."""
    p = Path(name)
    if p.exists():
        return p
    stem = p.name if p.suffix == ".toml" else p.name + ".toml"
    shipped = scene_dir() / stem
    if shipped.is_file():
        return shipped
    raise SceneError(f"scene {str(name)!r}: no such file, and no shipped scene of that name "
                     f"(shipped: {', '.join(shipped_scenes())})")


def shipped_scenes() -> list[str]:
    return sorted(p.stem for p in scene_dir().glob("*.toml"))


def load_scene(name: str | Path, overrides=None) -> Scene:
    """Load and validate a scene file, then apply ``section.key`` overrides."""
    path = scene_path(name)
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as err:
            raise SceneError(f"scene {str(path)!r}: not valid TOML: {err}") from None
    return validate_scene(data).with_overrides(overrides)
