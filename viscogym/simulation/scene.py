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
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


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


class Initial(_Section):
    theta: float = Field(0.0, ge=-100.0, le=100.0, description="initial polarity angle, radians")
    x: float = Field(0.0, ge=-1e6, le=1e6, description="initial centre of mass x, L")
    y: float = Field(0.0, ge=-1e6, le=1e6, description="initial centre of mass y, L")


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
    if not overrides:
        return {}
    if isinstance(overrides, dict):
        return dict(overrides)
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
        where = f"{loc} = {e['input']!r}" if loc else ""
        lines.append(f"{where}: {msg}" + (f" (allowed: {allowed})" if allowed and allowed not in msg else ""))
    return "invalid scene: " + "; ".join(lines)


def validate_scene(data: dict[str, Any]) -> Scene:
    """Validate a plain dict (as read from TOML) into a :class:`Scene`."""
    try:
        return Scene.model_validate(data)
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
