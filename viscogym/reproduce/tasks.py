"""The simulation behind every figure: one point of a sweep -> a dict of plain numbers.

:func:`run_point` is the sweep function (top-level, picklable); ``point["task"]`` picks one of
:data:`TASKS`. Every task builds the scene ``paper-symmetric`` with the implicit integrator, N =
``point["n"]`` beads and the ``section.key`` overrides in ``point["over"]``, starts straight rods
at the given angles (centre of mass at the origin) and reduces the run to numbers. All of it is
deterministic: the same point gives the same bits. Units: L = 1, tau = 1, xi_perp = 1 per length;
Omega in rad per beat (= Omega tau), speeds in L per beat (= v tau / L).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from viscogym.analysis import fits as analysis
from viscogym.analysis import theory
from viscogym.analysis.measure import summarise
from viscogym.simulation.chain import chain_from_scene
from viscogym.simulation.scene import load_scene, scene_path
from viscogym.utils.fingerprint import source_fingerprint
from viscogym.simulation.swimmers import SubdividedStepWarning, Swimmers

SCENE = "paper-symmetric"
PATH_SCENE = "viscotaxis"
"""The scene of the ``path`` task (the environments' flagellum, N = 30, whose calibration table is
shipped for the orientation model)."""
SHAPES_PER_BEAT = 64


def code_version() -> str:
    """Fingerprint of the code a point's result depends on: the simulation and measurement modules,
    this file and the scene file. ``viscogym reproduce`` puts it into every point, so stored results
    of older code are never reused (their keys differ)."""
    return source_fingerprint(extra=(__file__, scene_path(SCENE), scene_path(PATH_SCENE)))


def scene_for(point: dict, beats: int | None = None, transient: int | None = None):
    over = {"integrator.kind": "implicit", "flagellum.beads": int(point["n"]),
            **point.get("over", {})}
    if beats is not None:
        over["run.beats"] = int(beats)
    if transient is not None:
        over["run.transient"] = int(transient)
    return load_scene(SCENE, over)


class RescaledSwimmers(Swimmers):
    """Swimmers in physical units other than L = tau = xi_perp = 1: beat frequency ``omega``,
    bending rigidity ``kappa`` and friction scaled by ``xi_scale`` (the bond spring follows kappa
    through flagellum.stiffness). The time step is the beat period over the steps per beat, so each
    beat is resolved exactly as in the dimensionless scene; Sp^4 = xi_scale omega / kappa."""

    def __init__(self, scene, batch: int, omega: float, kappa: float, xi_scale: float):
        super().__init__(scene, batch)
        self.period = 2.0 * math.pi / omega
        self.chain = chain_from_scene(scene, omega=omega, kappa=kappa, xi_scale=xi_scale)

    @property
    def dt(self) -> float:
        return self.period / self.steps_per_beat


# The three ways of moving along Sp^4 = L^4 xi_perp omega / kappa from the reference point
# (omega = 2 pi, kappa = 2 pi / 100, xi_perp = 1): vary kappa (the scene's own flagellum.sp4),
# vary omega at fixed kappa and xi_perp, or vary xi_perp at fixed omega and kappa.
COMBINATIONS = ("kappa", "omega", "xi")
REFERENCE_SP4 = 100.0


def make_swimmers(scene, batch: int, combo: str = "kappa", sp4: float | None = None) -> Swimmers:
    if combo == "kappa":
        return Swimmers(scene, batch=batch)
    kappa_ref = 2.0 * math.pi / REFERENCE_SP4
    if combo == "omega":
        return RescaledSwimmers(scene, batch, omega=2.0 * math.pi * sp4 / REFERENCE_SP4, kappa=kappa_ref, xi_scale=1.0)
    if combo == "xi":
        return RescaledSwimmers(scene, batch, omega=2.0 * math.pi, kappa=kappa_ref, xi_scale=sp4 / REFERENCE_SP4)
    raise ValueError(f"combination {combo!r}: expected one of {COMBINATIONS}")


def shape_measures(sw: Swimmers, shapes: np.ndarray) -> dict[str, np.ndarray]:
    """Per swimmer, from snapshots (S, B, N, 2) over one beat:

    - ``xi_ratio``: beat-averaged xi_R,F / xi_R,rod (uniform viscosity eta0; analysis.rotational_friction
      over the discrete straight rod of the same beads, theory.rod_rotational_drag);
    - ``l_eff``: mean end-to-end length L_eff / L;
    - ``wave_amplitude``: amplitude of the travelling wave h(s, t) = a cos(qs - omega t) + b sin(qs - omega t)
      fitted to the lateral bead displacement in the swimming frame, with a heave and a yaw per
      snapshot removed (the rigid-body rocking of the free flagellum), s the arclength from bead 0.
    """
    p = sw.chain
    rod = float(theory.rod_rotational_drag(p.xi_perp, p.b, p.n))
    eta = np.ones(p.n)
    s_count, batch = shapes.shape[:2]
    ratio = np.empty((s_count, batch))
    for s in range(s_count):
        for b in range(batch):
            ratio[s, b] = analysis.rotational_friction(p, shapes[s, b], eta) / rod
    l_eff = np.linalg.norm(shapes[:, :, 0, :] - shapes[:, :, -1, :], axis=-1)
    arc = np.arange(p.n) * p.b
    phase = p.q * arc[None, :] - 2.0 * math.pi * (np.arange(s_count) / s_count)[:, None]   # (S, N)
    rigid = np.stack([np.ones(p.n), arc - arc.mean()], axis=1)                             # (N, 2)
    proj = np.eye(p.n) - rigid @ np.linalg.pinv(rigid)       # removes heave + yaw of each snapshot
    basis = np.stack([np.cos(phase) @ proj, np.sin(phase) @ proj], axis=-1).reshape(-1, 2)
    wave = np.empty(batch)
    for b in range(batch):
        x = shapes[:, b]
        com = x.mean(axis=1, keepdims=True)
        axis = (x[:, 0] - x[:, -1]).mean(axis=0)
        axis /= np.linalg.norm(axis)
        lateral = ((x - com) @ np.array([-axis[1], axis[0]])) @ proj                      # (S, N)
        coef, *_ = np.linalg.lstsq(basis, lateral.reshape(-1), rcond=None)
        wave[b] = math.hypot(coef[0], coef[1])
    return {"xi_ratio": ratio.mean(axis=0), "l_eff": l_eff.mean(axis=0), "wave_amplitude": wave}


def _measure(point: dict, scene, thetas, combo: str = "kappa", sp4: float | None = None,
             friction: bool = False) -> dict:
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    sw = make_swimmers(scene, len(thetas), combo, sp4)
    sw.warm_up()
    sw.reset(thetas, np.zeros((len(thetas), 2)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)
        samples = sw.advance(scene.run.beats, scene.run.samples_per_beat)
        n_shapes = SHAPES_PER_BEAT if sw.steps_per_beat % SHAPES_PER_BEAT == 0 else scene.run.samples_per_beat
        shapes = sw.shapes(n_shapes)
    rows = summarise(scene, samples, shapes, 0.0, series=True)
    out = {
        "theta0": thetas.tolist(),
        "omega": [r["omega_tau"] for r in rows],
        "theta_mid": [r["theta_mid"] for r in rows],
        "speed": [r["speed"] for r in rows],
        "amplitude": [r["amplitude"] for r in rows],
        "substeps": int(sw.substeps.sum()),
    }
    if friction:
        out.update({k: v.tolist() for k, v in shape_measures(sw, shapes).items()})
    return out


# ------------------------------------------------------------------------------------------- tasks
def task_angles(point: dict) -> dict:
    """Swimmers at ``thetas``, ``beats`` beats, slope of the beat-averaged theta after ``transient``:
    per angle omega (Omega tau), theta_mid, speed, amplitude (and xi_ratio, l_eff if ``friction``)."""
    scene = scene_for(point, point.get("beats", 12), point.get("transient", 2))
    return _measure(point, scene, point["thetas"], point.get("combo", "kappa"), point.get("sp4"),
                    bool(point.get("friction", False)))


def task_rescaled(point: dict) -> dict:
    """:func:`task_angles` at sperm number ``sp4`` reached through the combination ``combo``."""
    sp4 = float(point["sp4"])
    p = {**point, "over": {**point.get("over", {}), "flagellum.sp4": sp4}}
    scene = scene_for(p, point.get("beats", 12), point.get("transient", 2))
    return _measure(p, scene, point["thetas"], point["combo"], sp4, bool(point.get("friction", False)))


def task_long(point: dict) -> dict:
    """One swimmer from ``theta0`` for up to ``beats`` beats, in chunks of ``chunk`` beats.

    Records the beat-averaged theta per beat (and the beat-averaged centre of mass if ``com``).
    Stops early when ``stop_windings`` is given and theta has turned that many full turns since the
    end of the transient, or when ``stop_converged`` is given and the last ``window`` beats drift by
    less than that many radians per beat. ``state`` says which: "rotating", "fixed" or "max_beats".
    """
    beats_max = int(point["beats"])
    chunk = int(point.get("chunk", 100))
    transient = int(point.get("transient", 2))
    window = int(point.get("window", 100))
    scene = scene_for(point, beats=max(chunk, transient + 1), transient=transient)
    sw = Swimmers(scene, batch=1)
    sw.warm_up()
    sw.reset(np.array([float(point["theta0"])]), np.zeros((1, 2)))
    spb = scene.run.samples_per_beat
    thetas, cx, cy = [], [], []
    state = "max_beats"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)
        while len(thetas) < beats_max:
            n = min(chunk, beats_max - len(thetas))
            s = sw.advance(n, spb)
            thetas += analysis.beat_average(s.theta, spb)[0].tolist()
            if point.get("com", False):
                cx += analysis.beat_average(s.com[..., 0], spb)[0].tolist()
                cy += analysis.beat_average(s.com[..., 1], spb)[0].tolist()
            th = np.asarray(thetas)
            if point.get("stop_windings") and len(th) > transient:
                if abs(th[-1] - th[transient]) >= 2.0 * math.pi * float(point["stop_windings"]):
                    state = "rotating"
                    break
            if point.get("stop_converged") and len(th) >= transient + window:
                slope, _ = analysis.linear_slope(th[-window:], np.arange(window, dtype=float))
                if abs(slope) < float(point["stop_converged"]):
                    state = "fixed"
                    break
    out = {"theta": thetas, "beats": len(thetas), "state": state, "substeps": int(sw.substeps.sum())}
    if point.get("com", False):
        out["com_x"], out["com_y"] = cx, cy
    return out


def task_length(point: dict) -> dict:
    """Wavelength ``wavelength`` (lambda / L) at the curvature amplitude of the small-amplitude relation
    A_b = Ac lambda^2 / (4 pi^2) for A_b / lambda = ``target``, i.e. Ac L = target (2 pi)^2 / lambda (the
    tangent-angle amplitude Ac / q = 2 pi target is the same at every lambda); then Omega at alpha =
    ``alpha`` from theta0 = 0, and speed, measured amplitudes and rotational friction in a uniform field."""
    lam = float(point["wavelength"])
    ac = float(point["target"]) * (2.0 * math.pi) ** 2 / lam
    over = {**point.get("over", {}), "flagellum.wavelength": lam, "flagellum.amplitude": ac}
    grad = {**point, "over": {**over, "field.kind": "comoving", "field.alpha": float(point["alpha"])}}
    g = _measure(grad, scene_for(grad, 12, 2), [0.0])
    uni = {**point, "over": {**over, "field.kind": "uniform", "field.alpha": 0.0}}
    u = _measure(uni, scene_for(uni, 12, 2), [0.0], friction=True)
    return {"ac": ac, "omega": g["omega"][0], "theta_mid": g["theta_mid"][0], "speed": u["speed"][0],
            "amplitude": u["amplitude"][0], "wave_amplitude": u["wave_amplitude"][0], "xi_ratio": u["xi_ratio"][0],
            "l_eff": u["l_eff"][0], "substeps": g["substeps"] + u["substeps"]}


def task_path(point: dict) -> dict:
    """Passive swimmers of the scene :data:`PATH_SCENE` with the overrides ``over`` (its model: the
    bead chain, or ``model.kind = "spp"``), one per heading of ``thetas``, from the origin for
    ``beats`` beats: the centre's x and y (L) after every ``every`` beats (from beat 0)."""
    from viscogym.simulation.orientation import make_swimmers

    every = int(point.get("every", 10))
    scene = load_scene(PATH_SCENE, {**point.get("over", {}), "run.samples_per_beat": 4})
    thetas = np.asarray(point["thetas"], dtype=float)
    sw = make_swimmers(scene, len(thetas))
    sw.reset(thetas, np.zeros((len(thetas), 2)))
    xs, ys = [np.zeros(len(thetas))], [np.zeros(len(thetas))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)
        for _ in range(int(point["beats"]) // every):
            s = sw.advance(every, 4)
            xs.append(s.com[:, -1, 0].copy())
            ys.append(s.com[:, -1, 1].copy())
    return {"x": np.stack(xs, axis=1).tolist(), "y": np.stack(ys, axis=1).tolist(), "every": every}


TASKS = {"angles": task_angles, "rescaled": task_rescaled, "long": task_long, "length": task_length,
         "path": task_path}


RESULT_BOUND = 1e7
"""Largest |value| of a stored result (positions reach 1e7 L at most; angles, rates and speeds far less)."""
PER_ANGLE = ("theta0", "omega", "theta_mid", "speed", "amplitude")
FRICTION = ("xi_ratio", "l_eff", "wave_amplitude")
LENGTH_KEYS = ("ac", "omega", "theta_mid", "speed", "amplitude", "wave_amplitude", "xi_ratio", "l_eff")


def _number(value, none: bool = True) -> bool:
    if value is None:
        return none
    return type(value) in (int, float) and math.isfinite(value) and abs(value) <= RESULT_BOUND


def _numbers(value, length: int, none: bool = True) -> bool:
    return isinstance(value, list) and len(value) == length and all(_number(v, none) for v in value)


def _count(value) -> bool:
    return type(value) is int and 0 <= value <= 10 ** 12


def result_error(point: dict, result) -> str | None:
    """Why ``result`` (read back from a results file) cannot be what :func:`run_point` returns for
    ``point``: its keys, types, lengths and finite numbers of physical size; None if it can."""
    task = point.get("task")
    if not isinstance(result, dict):
        return f"a {type(result).__name__}, not a mapping"
    if task in ("angles", "rescaled"):
        n = len(point["thetas"])
        keys = PER_ANGLE + (FRICTION if point.get("friction") else ())
        bad = [k for k in keys if not _numbers(result.get(k), n)]
        bad += [] if _count(result.get("substeps")) else ["substeps"]
    elif task == "long":
        theta = result.get("theta")
        n = len(theta) if isinstance(theta, list) else -1
        bad = [] if 0 <= n <= int(point["beats"]) and _numbers(theta, n, none=False) else ["theta"]
        bad += [k for k in (("com_x", "com_y") if point.get("com") else ()) if not _numbers(result.get(k), n, False)]
        bad += [] if result.get("beats") == n else ["beats"]
        bad += [] if result.get("state") in ("rotating", "fixed", "max_beats") else ["state"]
        bad += [] if _count(result.get("substeps")) else ["substeps"]
    elif task == "length":
        bad = [k for k in LENGTH_KEYS if not _number(result.get(k))]
        bad += [] if _count(result.get("substeps")) else ["substeps"]
    elif task == "path":
        every = result.get("every")
        rows = int(point["beats"]) // every + 1 if type(every) is int and every >= 1 else -1
        bad = [k for k in ("x", "y") if not (isinstance(result.get(k), list) and len(result[k]) == len(point["thetas"])
                                             and all(_numbers(r, rows, none=False) for r in result[k]))]
        bad += [] if every == point.get("every", 10) else ["every"]
    else:
        return f"a result of an unknown task {task!r}"
    extra = sorted(set(result) - set(_KEYS.get(task, ())))
    if bad or extra:
        return f"{', '.join(bad + [f'{k} (not a key of it)' for k in extra])} of a {task} point"
    return None


_KEYS = {"angles": PER_ANGLE + FRICTION + ("substeps",), "rescaled": PER_ANGLE + FRICTION + ("substeps",),
         "long": ("theta", "beats", "state", "substeps", "com_x", "com_y"), "length": LENGTH_KEYS + ("substeps",),
         "path": ("x", "y", "every")}
"""The keys a result of each task may hold."""


def run_point(point: dict) -> dict:
    """The sweep function of ``viscogym reproduce``: dispatch on ``point["task"]``."""
    try:
        task = TASKS[point["task"]]
    except KeyError:
        raise ValueError(f"point task {point.get('task')!r}: expected one of {sorted(TASKS)}") from None
    return task(point)
