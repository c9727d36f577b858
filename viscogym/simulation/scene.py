"""Scene files: a validated description of one simulation (TOML in ``envs/``).

Every quantity is dimensionless in the units of docs/conventions.md: lengths in L, times in tau,
viscosity in eta0, friction per length in xi_perp(eta0). Unknown keys and out-of-range values
raise :class:`SceneError` naming the key, the value and the allowed range.
"""
from __future__ import annotations

import math
import tomllib
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from viscogym.physics.params import LOG_ETA_RUN_LIMIT
from viscogym.simulation.chain import steps_per_beat
from viscogym.utils import files
from viscogym.utils.validation import split_override


class SceneError(ValueError):
    """A scene value is missing, unknown or outside its allowed range."""


def one_line(value, width: int = 80) -> str:
    """repr(value) for an error message: on one line, at most about ``width`` characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= width else text[:width - 3] + "..."


class _Section(BaseModel):
    """Strict: a string is not a number, 1 or "yes" is not a boolean, 30.0 is not a count; NaN and
    infinities are refused as such."""
    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True, allow_inf_nan=False)


MIN_BONDS_PER_WAVELENGTH = 4
"""The shortest wave the chain resolves: lambda >= 4 b."""

FLAGELLUM_MINIMA = {"sp4": 1e-3, "mass": 1e-9, "stiffness": 1e-9}
"""Smallest flagellum.sp4, .mass and .stiffness (besides the > 0 of their fields): below them the
bond spring k = kappa / (stiffness b^2) and the verlet step count 1 / dt leave floating point."""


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
            raise ValueError(f"flagellum.wavelength = {self.wavelength}: the chain of flagellum.beads = "
                             f"{self.beads} (b = {b:.3g} L) does not resolve it; allowed: >= "
                             f"{MIN_BONDS_PER_WAVELENGTH} b = {MIN_BONDS_PER_WAVELENGTH * b:.3g} (or more beads)")
        return self

    @model_validator(mode="after")
    def _not_vanishing(self):
        for key, low in FLAGELLUM_MINIMA.items():
            if getattr(self, key) < low:
                raise ValueError(f"flagellum.{key} = {getattr(self, key)}: too small for the chain's springs "
                                 f"and time step; allowed: >= {low:g}")
        return self


GRID_NODES_LIMIT = 2048
"""Most nodes per side of a grid field (2048^2 nodes are 32 MiB per grid)."""


class ViscosityField(_Section):
    kind: Literal["uniform", "comoving", "linear", "exponential", "grid"] = "uniform"
    alpha: float = Field(0.0, ge=-100.0, le=100.0, description="relative gradient L |grad eta| / eta0")
    direction: float = Field(math.pi / 2, ge=-2 * math.pi, le=2 * math.pi,
                             description="gradient direction at t = 0, radians from +x")
    floor: float = Field(0.05, gt=0.0, le=1.0, description="lowest eta / eta0 of the linear field")
    rotation_rate: float = Field(0.0, ge=-10.0, le=10.0,
                                 description="rate at which the gradient direction turns, rad / tau "
                                             "(comoving, linear, exponential)")
    # grid fields: eta / eta0 from a .npy file, or ln eta from a named generator
    grid_file: str = Field("", max_length=4096,
                           description="grid: .npy file of eta / eta0 at the nodes, shape (ny, nx); "
                                       "relative to the scene file; empty: use the generator")
    generator: Literal["patches", "random", "peak"] = Field(
        "patches", description="grid: Gaussian patches, a smooth random field, or a single peak")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="grid: seed of the generator")
    nodes: int = Field(96, ge=4, le=GRID_NODES_LIMIT, description="grid: generated nodes per side")
    spacing: float = Field(0.5, gt=0.0, le=1e3, description="grid: node spacing h, L")
    contrast: float = Field(1.5, ge=0.0, le=10.0,
                            description="grid: ln eta scale: peak height (patches, peak), std (random)")
    correlation_length: float = Field(3.0, gt=0.0, le=1e4,
                                      description="grid: patch or peak width, or the random field's "
                                                  "correlation length, L")
    patches: int = Field(8, ge=1, le=1000, description="grid: number of Gaussian patches")
    boundary: Literal["clamp", "periodic"] = Field(
        "clamp", description="grid: beyond the edge, the nearest edge value (clamp) or the grid repeated")

    @model_validator(mode="after")
    def _comoving_positive(self):
        if self.kind == "comoving" and abs(self.alpha) >= 2.0:
            raise ValueError(f"field.alpha = {self.alpha}: the comoving field needs |alpha| < 2 "
                             "so that eta stays positive over the flagellum")
        return self

    @model_validator(mode="after")
    def _rotation_of_a_gradient(self):
        if self.rotation_rate != 0.0 and self.kind in ("uniform", "grid"):
            raise ValueError(f"field.rotation_rate = {self.rotation_rate}: a {self.kind} field has no "
                             "gradient direction to turn; allowed: 0, or field.kind comoving, linear or exponential")
        return self

    @model_validator(mode="after")
    def _grid_resolves_its_features(self):
        if self.kind == "grid" and not self.grid_file and self.correlation_length < 2.0 * self.spacing:
            raise ValueError(f"field.correlation_length = {self.correlation_length}: the grid of "
                             f"field.spacing = {self.spacing} does not resolve it; allowed: >= 2 x spacing "
                             f"= {2.0 * self.spacing:g}")
        return self


class Integrator(_Section):
    kind: Literal["verlet", "implicit"] = "implicit"
    order: Literal[2, 3] | None = Field(None, description="implicit: order of the BDF formula, 3 (stiffly stable, "
                                                          "Omega1 within 0.01 % at its default 96 steps per beat, "
                                                          "refused below Sp^4 eta / eta0 = 0.1) or 2 (L-stable, "
                                                          "128 steps per beat by default, Omega1 within 0.5 %); "
                                                          "unset: 3 where the scene stays at Sp^4 eta / eta0 >= 1, "
                                                          "else 2 (docs/numerics.md)")
    steps_per_beat: int | None = Field(None, ge=1, le=10_000_000,
                                       description="time steps per beat (None: the integrator's default); "
                                                   "rounded up to a multiple of run.samples_per_beat")
    tolerance: float | None = Field(None, ge=1e-4, le=0.2,
                                    description="implicit: relative accuracy of the beat-averaged motion "
                                                "(rotation rate, speed); the integrator picks its steps per "
                                                "beat from a pilot of its own error (docs/numerics.md)")

    @model_validator(mode="after")
    def _one_way_to_set_the_step(self):
        if self.tolerance is not None and self.steps_per_beat is not None:
            raise ValueError(f"integrator.tolerance = {self.tolerance} and integrator.steps_per_beat = "
                             f"{self.steps_per_beat}: set one of them (the tolerance picks the steps)")
        if self.order is not None and self.order != 2 and self.kind != "implicit":
            raise ValueError(f"integrator.order = {self.order}: only for integrator.kind = 'implicit' "
                             "(verlet is a splitting of its own order); allowed: 2 or unset with verlet")
        if self.tolerance is not None and self.kind != "implicit":
            raise ValueError(f"integrator.tolerance = {self.tolerance}: only for integrator.kind = 'implicit' "
                             "(verlet's step is set by its stability bound)")
        return self


BDF3_MIN_SP4 = 0.1
"""An explicit integrator.order = 3 is refused where the local Sp^4 eta / eta0 can fall below this:
there BDF3's beat-to-beat rotation turns erratic (N = 30, uniform field, C0 L = 0.1, Omega tau =
-0.0335 at BDF2 1024 steps: BDF3 at 64 steps -0.038 at Sp^4 = 0.01 and +0.135 at 1e-3, at 192
steps -0.021 at 1e-3; BDF2 at 128 steps -0.0335 at all three; docs/numerics.md)."""
BDF3_DEFAULT_SP4 = 1.0
"""An unset integrator.order takes BDF3 only where the scene stays at Sp^4 eta / eta0 >= this, 10x
above BDF3_MIN_SP4 (at 0.1 only BDF3's first beat from the straight rod was off)."""
SWIM_SPEED_BOUND = 0.16
"""L / tau no swimmer exceeds (the passive speed at eta0 is 0.147 at N = 30): the reach of a run."""

POSITION_LIMIT = 1e6
"""|x|, |y| of a start position at most this (L): beyond it the bead spacing nears round-off."""

LOG_ETA_LIMIT = LOG_ETA_RUN_LIMIT - 5.0
"""|ln(eta / eta0)| at a start position at most this (eta from 3e-7 to 3e6 eta0), 5 below the
limit at which a run stops (LOG_ETA_RUN_LIMIT = 20, where the overdamped step
loses its accuracy; docs/numerics.md)."""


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


BEAT_WORK_LIMIT = {"implicit": 2e7, "verlet": 5e8}
"""Most bead-steps (steps per beat x beads x swimmers) one beat may take, per integrator: about 20 s
(implicit) and 70 s (verlet) of one core on a slow machine (1e6 implicit, 7e6 verlet bead-steps per
second). One beat is what one environment step (and the smallest chunk of a measurement) runs in
one compiled call, so Ctrl-C answers after it; a scene whose beat is above the limit is refused,
not run. The verlet default reaches it at N = 150 (N = 50: 3e7, N = 100: 1.9e8)."""


def beat_work(scene: Scene) -> float:
    """Bead-steps of one beat of one swimmer: the steps per beat that :class:`Swimmers` will take
    (the integrator's default when unset, rounded up to a multiple of run.samples_per_beat) x beads."""
    return float(steps_per_beat(scene) * scene.flagellum.beads)


def beat_work_error(scene: Scene, swimmers: int = 1) -> str | None:
    """Why one beat of ``swimmers`` swimmers of ``scene`` would take too long (above
    :data:`BEAT_WORK_LIMIT`), or None."""
    kind = scene.integrator.kind
    work, limit = beat_work(scene) * swimmers, BEAT_WORK_LIMIT[kind]
    if work <= limit:
        return None
    requested = scene.integrator.steps_per_beat
    if requested is not None:
        steps = f"integrator.steps_per_beat = {requested}"
    else:
        default = f"the {kind} default"
        if kind == "verlet":
            default += ": more as flagellum.mass, flagellum.stiffness or flagellum.sp4 shrink"
        steps = f"{work / swimmers / scene.flagellum.beads:.4g} steps per beat ({default})"
    who = f"{swimmers} swimmers x " if swimmers > 1 else ""
    return (f"one beat of {who}flagellum.beads = {scene.flagellum.beads} x {steps} = {work:.3g} bead-steps, "
            f"above the limit of {limit:.0e} for the {kind} integrator; allowed: "
            f"{'swimmers x ' if swimmers > 1 else ''}beads x steps per beat <= {limit:.0e}")


class Noise(_Section):
    """Rotational noise on every swimmer (thermal or intrinsic fluctuations of the beat)."""
    rotational_diffusion: float = Field(0.0, ge=0.0, le=10.0,
                                        description="D_r, 1 / tau: Var(theta) grows by 2 D_r per tau")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="seed of the noise streams (environments: the reset seed)")


class Model(_Section):
    """Which model moves the swimmers: the bead chain, or the orientation model calibrated on it."""
    kind: Literal["bead-chain", "spp"] = Field(
        "bead-chain", description="bead-chain: the flagellum itself; spp: a self-propelled particle with "
                                  "the chain's rates (Omega0, Omega1, v, drift) from a calibration table")
    rates: str = Field("", max_length=4096,
                       description="spp: calibration table (.json, from `viscogym calibrate`), relative to "
                                   "the scene file; empty: the shipped table of this flagellum")
    steps_per_beat: int = Field(4, ge=1, le=4096,
                                description="spp: midpoint steps per beat (rounded up to a multiple of "
                                            "run.samples_per_beat)")


class Env(_Section):
    """Keys read only by the Gymnasium environments."""
    c0_max: float = Field(0.3, gt=0.0, le=5.0, description="C0 L applied at action = +1")
    max_beats: int = Field(200, ge=1, le=1_000_000, description="beats before truncation")
    target_eta: float | None = Field(None, gt=0.0, description="eta / eta0 that terminates the episode")
    min_eta: float | None = Field(None, gt=0.0, le=1.0,
                                  description="eta / eta0 at or below which the episode ends (the bottom of a "
                                              "gradient task; observed as ln eta, avoided by climbing)")
    random_direction: bool = False
    random_theta: bool = True
    sensing_noise: float = Field(0.0, ge=0.0, le=5.0, description="std of ln-normal noise on observed eta")
    observation: Literal["compass", "egocentric"] = Field(
        "compass", description="compass: (cos theta, sin theta, ln eta); egocentric: what a cell senses (no angle)")
    random_landscape: bool = Field(False, description="grid field: a new landscape from field.generator per "
                                                      "episode, seeded by the environment's generator")
    top_region: float | None = Field(None, gt=0.0, le=1.0,
                                     description="grid field: the episode ends once ln eta is within this "
                                                 "fraction of the landscape's ln eta range below its highest node")
    top_bonus: float = Field(1.0, ge=0.0, le=100.0, description="reward on reaching the top region")

    @model_validator(mode="after")
    def _target_above_the_bottom(self):
        if self.target_eta is not None and self.min_eta is not None and self.target_eta <= self.min_eta:
            raise ValueError(f"env.target_eta = {self.target_eta:g}: at or below env.min_eta = {self.min_eta:g}, "
                             f"so every episode would end at once; allowed: env.target_eta > env.min_eta")
        return self


class Scene(_Section):
    description: str = ""
    flagellum: Flagellum = Field(default_factory=Flagellum)
    field: ViscosityField = Field(default_factory=ViscosityField)
    integrator: Integrator = Field(default_factory=Integrator)
    initial: Initial = Field(default_factory=Initial)
    run: Run = Field(default_factory=Run)
    noise: Noise = Field(default_factory=Noise)
    model: Model = Field(default_factory=Model)
    env: Env = Field(default_factory=Env)

    @model_validator(mode="after")
    def _landscape_keys_need_a_grid(self):
        f, e = self.field, self.env
        if e.random_landscape and (f.kind != "grid" or f.grid_file):
            raise ValueError("env.random_landscape = true: needs field.kind = 'grid' with a generator "
                             "(and no field.grid_file)")
        if e.top_region is not None and f.kind != "grid":
            raise ValueError(f"env.top_region = {e.top_region}: needs field.kind = 'grid' (a landscape has a top)")
        return self

    @model_validator(mode="after")
    def _file_keys_of_another_kind(self):
        """A file that would never be read is a mistake, not a default: refuse it."""
        if self.field.grid_file and self.field.kind != "grid":
            raise ValueError(f"field.grid_file = {one_line(self.field.grid_file, 200)}: read only by a grid field; "
                             f"allowed: field.kind = 'grid' (this scene's is {self.field.kind!r}), or no field.grid_file")
        if self.model.rates and self.model.kind != "spp":
            raise ValueError(f"model.rates = {one_line(self.model.rates, 200)}: read only by the orientation model; "
                             f"allowed: model.kind = 'spp' (this scene's is {self.model.kind!r}), or no model.rates")
        return self

    @model_validator(mode="after")
    def _bdf3_where_it_is_accurate(self):
        low = self.lowest_sp4()
        if self.integrator.kind == "implicit" and self.integrator.order == 3 and low is not None and low < BDF3_MIN_SP4:
            raise ValueError(f"integrator.order = 3: this scene reaches Sp^4 eta / eta0 = {low:.3g} (flagellum.sp4 = "
                             f"{self.flagellum.sp4:g} x the lowest eta of its field), where BDF3 is inaccurate; "
                             f"allowed: order 2 (or unset), or Sp^4 eta / eta0 >= {BDF3_MIN_SP4:g} everywhere "
                             "(for an exponential field: env.min_eta)")
        return self

    def lowest_log_eta(self) -> float | None:
        """The lowest ln(eta / eta0) a bead of a run of this scene can meet (within L / 2 of the
        centre; swimming at most SWIM_SPEED_BOUND for max(run.beats, env.max_beats) beats in an
        exponential field, or down to env.min_eta where the environments end an episode); None for
        a grid file (not read here)."""
        f = self.field
        if f.kind == "uniform":
            return 0.0
        if f.kind == "comoving":
            return math.log(1.0 - abs(f.alpha) / 2.0)
        if f.kind == "linear":
            return math.log(f.floor) if f.alpha else 0.0
        if f.kind == "grid":
            if f.grid_file:
                return None
            return -f.contrast * (4.0 if f.generator == "random" else 1.0)
        low = -abs(f.alpha) * self.reach()
        if self.env.min_eta is not None:
            low = max(low, math.log(self.env.min_eta))
        return low - abs(f.alpha) / 2.0

    def reach(self) -> float:
        """The farthest a swimmer's centre can get from the origin in a run, L: its start's distance
        plus SWIM_SPEED_BOUND for max(run.beats, env.max_beats) beats."""
        return math.hypot(self.initial.x, self.initial.y) + SWIM_SPEED_BOUND * max(self.run.beats, self.env.max_beats)

    def lowest_sp4(self) -> float | None:
        """flagellum.sp4 x the lowest eta / eta0 of :meth:`lowest_log_eta` (None: not known)."""
        low = self.lowest_log_eta()
        return None if low is None else self.flagellum.sp4 * math.exp(low)

    @property
    def bdf_order(self) -> int:
        """The order the integrator runs at: integrator.order, or when unset BDF3 where the scene
        stays at Sp^4 eta / eta0 >= BDF3_DEFAULT_SP4 and BDF2 elsewhere; 2 for verlet (a
        second-order splitting)."""
        if self.integrator.kind == "verlet":
            return 2
        if self.integrator.order is not None:
            return self.integrator.order
        low = self.lowest_sp4()
        return 3 if low is not None and low >= BDF3_DEFAULT_SP4 else 2

    @model_validator(mode="after")
    def _start_in_range(self):
        error = start_log_eta_error(self.field, self.initial.x, self.initial.y)
        if error:
            raise ValueError(f"initial.x, initial.y: {error}")
        reach = abs(self.field.alpha) * math.hypot(self.initial.x, self.initial.y)
        if self.env.random_direction and self.field.kind == "exponential" and reach > LOG_ETA_LIMIT:
            raise ValueError(f"initial.x, initial.y = ({self.initial.x:g}, {self.initial.y:g}): with env.random_direction "
                             f"the gradient may point along the start, where |ln(eta/eta0)| = |field.alpha| |r| = "
                             f"{reach:.4g}; allowed: <= {LOG_ETA_LIMIT:g} (start nearer the origin, or a smaller "
                             "field.alpha)")
        error = beat_work_error(self)
        if error:
            raise ValueError(error)
        return self

    def with_overrides(self, overrides: dict[str, Any] | list[str] | None) -> "Scene":
        """Return a copy with ``section.key`` overrides (dict, or ``section.key=value`` strings)."""
        data = self.model_dump()
        for dotted, value in _parse_overrides(overrides).items():
            section, _, key = dotted.partition(".") if isinstance(dotted, str) else ("", "", "")
            if not key or section not in data or not isinstance(data[section], dict):
                raise SceneError(f"override {one_line(dotted)}: expected section.key with section in "
                                 f"{sorted(k for k, v in data.items() if isinstance(v, dict))}")
            data[section][key] = value
        return validate_scene(data)


def _parse_overrides(overrides) -> dict[str, Any]:
    """A dict as it is; ``section.key=value`` strings (one string, or a list) parsed as TOML values."""
    if overrides is None:
        return {}
    if isinstance(overrides, dict):
        return dict(overrides)
    if isinstance(overrides, str):
        overrides = [overrides]
    if not isinstance(overrides, (list, tuple)) or not all(isinstance(item, str) for item in overrides):
        raise SceneError(f"overrides = {one_line(overrides)}: expected a dict or 'section.key=value' strings")
    parsed = {}
    for item in overrides:
        split = split_override(item, "override")
        if isinstance(split, str):
            raise SceneError(split)
        key, raw = split
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
        parsed[key] = value
    return parsed


SHOWN_ERRORS = 3
"""Most errors one SceneError lists (the rest are counted): a scene of 60000 unknown keys is one line."""


def _format_error(err: ValidationError) -> str:
    lines = []
    errors = err.errors()
    for e in errors[:SHOWN_ERRORS]:
        loc = ".".join(str(p) for p in e["loc"])
        ctx = e.get("ctx", {})
        if e["type"] == "extra_forbidden":
            lines.append(_unknown_key(e["loc"], e["input"]))
            continue
        bounds = {"ge": ">=", "gt": ">", "le": "<=", "lt": "<"}
        allowed = " and ".join(f"{op} {ctx[name]}" for name, op in bounds.items() if name in ctx)
        msg = e["msg"].removeprefix("Value error, ")
        if isinstance(e["input"], dict):         # a section: its validator's message names the keys
            where = "" if msg.startswith(loc) else loc
        else:
            where = f"{loc} = {one_line(e['input'])}" if loc else ""
        lines.append((f"{where}: {msg}" if where else msg) + (f" (allowed: {allowed})" if allowed and allowed not in msg else ""))
    more = f"; and {len(errors) - SHOWN_ERRORS} more errors" if len(errors) > SHOWN_ERRORS else ""
    return "invalid scene: " + "; ".join(lines) + more


def _unknown_key(loc: tuple, value) -> str:
    """The error for an unknown key: the key (non-ASCII letters escaped, so that a look-alike shows),
    the nearest allowed name and every allowed one."""
    import difflib

    section = Scene.model_fields.get(loc[0]) if len(loc) == 2 else None
    allowed = list((section.annotation if section else Scene).model_fields)
    name = str(loc[-1])
    shown = ".".join(ascii(str(p))[1:-1] for p in loc)
    text = f"unknown key '{shown}' = {one_line(value)}"
    if not name.isascii():
        text += " (it holds non-ASCII letters)"
    close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
    if close:
        text += f"; did you mean {close[0]!r}?"
    where = f"[{loc[0]}]" if section else "a scene"
    return text + f"; allowed in {where}: {', '.join(allowed)}"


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
    if not isinstance(name, (str, PathLike)):
        raise SceneError(f"scene = {one_line(name)}: expected a scene file path or the name of a shipped scene")
    p = Path(name)
    if _exists(p, Path.is_file):
        return p
    if _exists(p, Path.exists):
        raise SceneError(f"scene {one_line(str(name), 300)}: not a regular file (a directory?); "
                         "expected a scene TOML file")
    stem = p.name if p.suffix == ".toml" else p.name + ".toml"
    shipped = scene_dir() / stem
    if _exists(shipped, Path.is_file):
        return shipped
    raise SceneError(f"scene {one_line(str(name), 300)}: no such file, and no shipped scene of that name "
                     f"(shipped: {', '.join(shipped_scenes())})")


def _exists(path: Path, test) -> bool:
    """``test(path)`` (Path.exists, Path.is_file), False where the name itself is an error (too long)."""
    try:
        return test(path)
    except OSError:
        return False


def shipped_scenes() -> list[str]:
    return sorted(p.stem for p in scene_dir().glob("*.toml"))


def load_scene(name: str | Path, overrides=None) -> Scene:
    """Load and validate a scene file, then apply ``section.key`` overrides."""
    path = scene_path(name)
    where = f"scene {one_line(str(path), 300)}"
    try:
        data = tomllib.loads(files.read_text(path, "scene", SCENE_FILE_LIMIT).removeprefix("\ufeff"))  # a BOM: fine
    except files.UserFileError as err:
        raise SceneError(f"{err}; expected a scene TOML file") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{where}: not valid TOML: {' '.join(str(err).split())}") from None
    except RecursionError:
        raise SceneError(f"{where}: nested too deeply; expected a scene TOML file") from None
    except ValueError as err:            # e.g. an integer of more than 4300 digits
        raise SceneError(f"{where}: {str(err).splitlines()[0]}") from None
    if not data:
        raise SceneError(f"{where}: empty (no keys); a scene file sets at least one section, e.g. [flagellum]")
    for section, key in (("field", "grid_file"), ("model", "rates")):     # relative to the scene file
        value = data.get(section, {}).get(key) if isinstance(data.get(section), dict) else None
        if isinstance(value, str) and value and not Path(value).is_absolute():
            data[section][key] = str(path.parent / value)
    try:
        scene = validate_scene(data)
    except SceneError as err:
        raise SceneError(f"{where}: {err}") from None
    return scene.with_overrides(overrides)


SCENE_FILE_LIMIT = 1 << 20
"""Largest scene file read, bytes (a scene is a few hundred bytes)."""
