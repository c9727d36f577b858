"""Property-based fuzzing (hypothesis) of every scene key and every environment argument.

The property, everywhere: a call either succeeds with finite outputs (observations inside the
observation space, finite rewards and info numbers; a diverging simulation truncates with
``info["reason"]``), or raises the exception docs/bad-input.md names for that input (SceneError,
ValueError, TypeError) with a one-line message naming the parameter. Never a NaN, never a stray
IndexError / OverflowError / ZeroDivisionError, never a run longer than a beat of a small chain.

The scene keys are read from the pydantic models, so a new key is fuzzed without editing this file;
the environment arguments from the constructors' signatures and ``SHORTCUTS``. Each finding of the
fuzzing is pinned by an ``@example``. Runs are reproducible (``derandomize=True``, no database).
"""
import contextlib
import inspect
import io
import math
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from pydantic import BaseModel

import viscogym  # noqa: F401  (registers the ids)
from viscogym import cli
from viscogym.envs.engine import RESET_OPTIONS, SHORTCUTS
from viscogym.envs.env import ViscotaxisEnv
from viscogym.registration import ENVIRONMENTS
from viscogym.envs.vector_env import ViscotaxisVectorEnv
from viscogym.simulation import Scene, SceneError, load_scene, validate_scene
from viscogym.simulation.scene import BEAT_WORK_LIMIT, beat_work

FUZZ = settings(derandomize=True, database=None, deadline=10_000, print_blob=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
SMALL = {"beads": 10, "max_beats": 3}
RUN_BUDGET = {kind: limit / 200 for kind, limit in BEAT_WORK_LIMIT.items()}
"""Bead-steps per beat this file runs (about 0.1 s); longer scenes are only built (and beyond
BEAT_WORK_LIMIT refused)."""


# -- what the inputs are ---------------------------------------------------------------------------
def scene_keys(model=Scene, prefix=""):
    """Every ``section.key`` (and top-level key) of the scene models, with its pydantic field."""
    for name, field in model.model_fields.items():
        if isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel):
            yield from scene_keys(field.annotation, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", field


KEYS = dict(scene_keys())
SECTION_KEYS = sorted(k for k in KEYS if "." in k)
ENV_ARGS = sorted({*inspect.signature(ViscotaxisEnv.__init__).parameters, *SHORTCUTS} - {"self", "kwargs"})
VEC_ARGS = sorted({*inspect.signature(ViscotaxisVectorEnv.__init__).parameters, *SHORTCUTS} - {"self", "kwargs"})

SPECIAL = [0, 0.0, -0.0, 1, -1, 3, 0.5, -0.5, 5e-324, -5e-324, 1e-300, 1e300, -1e300, 2**31, 2**63, 2**64,
           10**400, -10**400, math.nan, math.inf, -math.inf, math.pi, 2 * math.pi, 100.0, 1e6, 1e7, 2000, 4096]
NUMBERS = st.one_of(st.sampled_from(SPECIAL), st.integers(), st.floats(),
                    st.floats(width=32).map(np.float32), st.integers(-2**63, 2**63 - 1).map(np.int64))
WILD = st.one_of(NUMBERS, st.booleans(), st.none(), st.text(max_size=12),
                 st.sampled_from(["30", "1e3", "nan", "inf", "yes", "uniform", "verlet", "exponential", ""]),
                 st.lists(NUMBERS, max_size=3), st.dictionaries(st.text(max_size=3), NUMBERS, max_size=2),
                 st.just(np.arange(3.0)), st.just(np.arange(100)), st.just(1 + 2j))


def bounds(field):
    """The numbers at and around a field's ge/gt/le/lt bounds (and its default)."""
    out = [field.default] if isinstance(field.default, (int, float)) else []
    for m in field.metadata:
        for name in ("ge", "gt", "le", "lt"):
            b = getattr(m, name, None)
            if b is not None:
                out += [b, b - 1, b + 1, np.nextafter(float(b), -math.inf), np.nextafter(float(b), math.inf)]
    return out


def values_for(key):
    """Anything at all, and the boundary values of that key."""
    bound = bounds(KEYS[key])
    return st.one_of(WILD, st.sampled_from(bound)) if bound else WILD


def set_key(data: dict, key: str, value) -> dict:
    section, _, leaf = key.rpartition(".")
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    if section:
        data.setdefault(section, {})[leaf] = value
    else:
        data[leaf] = value
    return data


BASE = load_scene("viscotaxis").model_dump()


@pytest.fixture(scope="module", autouse=True)
def compiled_kernels():
    """Compile (or load) every kernel first, so that no example's deadline includes numba."""
    for kind in ("implicit", "verlet"):
        over = {"integrator.kind": kind, "flagellum.mass": 0.1, "flagellum.beads": 5}
        for env in (gym.make("Viscotaxis-v0", overrides=over), gym.make_vec("Viscotaxis-v0", 2, overrides=over)):
            env.reset(seed=0)
            env.step(env.action_space.sample())


# -- the property ----------------------------------------------------------------------------------
def assert_one_line(err: BaseException, *names) -> None:
    """One line that names one of ``names`` (gymnasium's own suffix of TypeErrors of gym.make aside)."""
    message = str(err).split(" was raised from the environment creator for ")[0]
    assert message.strip() and "\n" not in message, repr(message)
    assert any(str(n) in message for n in names), (names, message)


def assert_finite_scene(scene: Scene) -> None:
    for section in scene.model_dump().values():
        for value in section.values() if isinstance(section, dict) else [section]:
            if isinstance(value, float):
                assert math.isfinite(value)
    assert beat_work(scene) <= BEAT_WORK_LIMIT[scene.integrator.kind]


def assert_good_step(space, obs, info, reward=0.0, truncated=None) -> None:
    """Finite observation inside the space, finite reward and info numbers; a diverged sim (after a
    step: truncated) has a one-line reason."""
    assert space.contains(obs) and np.all(np.isfinite(obs)), obs
    assert np.all(np.isfinite(reward)), reward
    for key, value in info.items():
        if key.startswith("_") or key == "reason":
            continue
        assert np.all(np.isfinite(np.asarray(value, dtype=float))), (key, value)
    assert np.all(np.asarray(info["eta"]) > 0.0)
    diverged = np.asarray(info["diverged"])
    if diverged.any():
        if truncated is not None:
            assert np.all(np.asarray(truncated)[diverged])
        reasons = np.atleast_1d(info["reason"])[np.atleast_1d(diverged)]
        assert all(isinstance(r, str) and r and "\n" not in r for r in reasons), reasons


# -- scene keys ------------------------------------------------------------------------------------
@pytest.mark.bad_input(
    'a beat above the work limit (beads x steps per beat x swimmers > 2e7 implicit, 5e8 verlet), e.g.'
    ' verlet with a tiny `flagellum.mass`',
    'scene, `--set`, `gym.make_vec(num_envs=...)`',
    '`SceneError` with the bead-steps, the limit and the keys: refused, not run (also `flagellum.sp4 '
    '>= 1e-3`, `mass`, `stiffness >= 1e-9`)',
    section='scenes',
    also=('tests/reliability/test_fuzz.py::test_any_make_vec_keywords_give_a_working_env_or_one_line',))
@settings(FUZZ, max_examples=400)
@given(kv=st.one_of([st.tuples(st.just(key), values_for(key)) for key in sorted(KEYS)]))
@example(kv=("flagellum.beads", {"a": 1}))      # lost the key's name: "invalid scene: Input should be ..."
@example(kv=("flagellum.beads", np.arange(100)))  # a multi-line message
@example(kv=("flagellum.beads", 3))             # named only flagellum.wavelength
@example(kv=("flagellum.mass", 5e-324))         # was accepted: the verlet step count overflowed (see below)
@example(kv=("integrator.steps_per_beat", 666657))   # 2e7 bead-steps per beat: refused, naming the key
def test_every_scene_key_takes_any_value_or_refuses_it_in_one_line(kv):
    key, value = kv
    try:
        scene = validate_scene(set_key(BASE, key, value))
    except SceneError as err:
        assert_one_line(err, key)
    else:
        assert_finite_scene(scene)


@settings(FUZZ, max_examples=150)
@given(items=st.lists(st.tuples(st.sampled_from(SECTION_KEYS), st.text(max_size=15)), max_size=3))
@example(items=[("flagellum.beads", "[" + ", ".join(map(str, range(200))) + "]")])   # was a multi-line message
def test_command_line_overrides_are_parsed_or_refused_in_one_line(items):
    """``--set section.key=value`` strings: any text after the = (TOML or not)."""
    overrides = [f"{key}={text}" for key, text in items]
    try:
        scene = load_scene("viscotaxis", overrides)
    except SceneError as err:
        assert_one_line(err, "override", *(k for k, _ in items))
    else:
        assert_finite_scene(scene)


@settings(FUZZ, max_examples=150)
@given(overrides=st.one_of(
    WILD, st.lists(st.one_of(st.text(max_size=10), NUMBERS), max_size=3),
    st.dictionaries(st.one_of(st.sampled_from(SECTION_KEYS), st.text(max_size=8), st.integers(), st.none()),
                    WILD, max_size=3)))
@example(overrides={1: 2})          # was AttributeError: 'int' object has no attribute 'partition'
@example(overrides=5)               # was TypeError: 'int' object is not iterable
@example(overrides={"flagellum.beads": np.arange(100)})   # was a multi-line message
def test_overrides_of_any_type_are_applied_or_refused_in_one_line(overrides):
    try:
        scene = load_scene("viscotaxis", overrides)
    except SceneError as err:
        keys = overrides if isinstance(overrides, dict) else []
        assert_one_line(err, "override", *keys)
    else:
        assert_finite_scene(scene)


EXTREMES = {"flagellum.sp4": [5e-324, 1e-300, 1e-3, 1e7], "flagellum.stiffness": [5e-324, 1e-12, 1e-9, 1.0],
            "flagellum.mass": [5e-324, 1e-12, 1e-9, 0.1], "flagellum.amplitude": [0.0, 40.0],
            "flagellum.friction_ratio": [1.0, 10.0], "flagellum.c0": [-5.0, 5.0],
            "field.floor": [5e-324, 1e-300, 1.0], "field.alpha": [-100.0, 100.0, 1.99, -1.99],
            "initial.theta": [-100.0, 100.0], "initial.x": [-1e6, 1e6], "initial.y": [-1e6, 1e6]}
"""In-range extremes of the keys the physics reads (the strategies below also draw inside the ranges)."""


def bound(field, *names):
    return next((getattr(m, n) for m in field.metadata for n in names if getattr(m, n, None) is not None), None)


def in_range(key):
    """A float key's extremes and any number inside its range (None for other keys)."""
    field = KEYS[key]
    lo, hi = bound(field, "ge", "gt"), bound(field, "le", "lt")
    if field.annotation is not float or lo is None or hi is None:
        return None
    return st.one_of(st.sampled_from(EXTREMES.get(key, [lo, hi])),
                     st.floats(lo, hi, exclude_min=bound(field, "gt") is not None))


RUN_KEYS = {
    "flagellum.beads": st.integers(3, 12),
    "integrator.kind": st.sampled_from(["implicit", "verlet"]),
    "integrator.steps_per_beat": st.one_of(st.none(), st.integers(1, 300), st.just(10_000_000)),
    "run.samples_per_beat": st.sampled_from([4, 5, 7, 32, 4096]),
    "field.kind": st.sampled_from(["uniform", "comoving", "linear", "exponential"]),
    "env.random_direction": st.booleans(),
    "env.sensing_noise": st.sampled_from([0.0, 5.0]),
    "env.target_eta": st.sampled_from([None, 5e-324, 1.0, 1e300]),
}
RUN_KEYS.update({k: in_range(k) for k in SECTION_KEYS
                 if k.startswith(("flagellum.", "field.", "initial.")) and in_range(k) is not None})


@settings(FUZZ, max_examples=120)
@given(over=st.fixed_dictionaries({}, optional=RUN_KEYS), actions=st.lists(st.floats(-2, 2), min_size=1, max_size=3))
@example(over={"integrator.kind": "verlet", "flagellum.mass": 1e-6}, actions=[0.0])  # minutes per beat: refused
@example(over={"integrator.kind": "verlet", "flagellum.mass": 1e-300}, actions=[0.0])  # was 1e+153 steps per beat
@example(over={"integrator.kind": "verlet", "flagellum.mass": 5e-324, "integrator.steps_per_beat": 100},
         actions=[0.0])                                             # was ZeroDivisionError in Swimmers
@example(over={"integrator.steps_per_beat": 10_000_000, "flagellum.beads": 12}, actions=[0.0])   # hours per beat
@example(over={"flagellum.sp4": 1e-300, "integrator.kind": "verlet"}, actions=[0.0])  # was bound 0: inf steps
@example(over={"flagellum.sp4": 1e-3}, actions=[1.0])                                 # diverges: truncated
@example(over={"flagellum.stiffness": 5e-324}, actions=[0.0])   # was ZeroDivisionError in chain_from_scene
@example(over={"field.kind": "exponential", "field.alpha": 100.0}, actions=[0.0])  # leaves |ln eta| <= 20: truncated
@example(over={"integrator.kind": "verlet", "flagellum.beads": 5, "flagellum.mass": 0.1}, actions=[1.0, -1.0])
def test_any_valid_scene_runs_finite_or_truncates_with_a_reason(over, actions):
    run_scene(over, actions)


@pytest.mark.slow
@settings(FUZZ, max_examples=60)
@given(over=st.fixed_dictionaries({}, optional=RUN_KEYS), actions=st.lists(st.floats(-2, 2), min_size=10, max_size=40))
def test_any_valid_scene_runs_long_episodes_finite(over, actions):
    run_scene(over, actions)


def run_scene(over: dict, actions: list[float]) -> None:
    """Scenes at the edges of every range: the single and the vector env run them with finite
    numbers (or truncate a diverging run with info["reason"]; the vector env then autoresets); a
    scene whose beat would be too long is refused, not run."""
    try:
        scene = load_scene("viscotaxis", {"flagellum.beads": 10, "env.max_beats": len(actions), **over})
    except SceneError as err:
        event("refused")
        assert_one_line(err, *over, "flagellum.wavelength", "flagellum.beads")
        return
    assert_finite_scene(scene)
    try:
        env = gym.make("Viscotaxis-v0", scene=scene)
    except SceneError as err:     # the verlet step above its stability bound, a target at or below the start
        event("refused")
        assert_one_line(err, "integrator.steps_per_beat", "env.target_eta")
        return
    if beat_work(scene) > RUN_BUDGET[scene.integrator.kind]:
        event("built, too long to run here")
        return
    obs, info = env.reset(seed=0)
    assert_good_step(env.observation_space, obs, info)
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        assert_good_step(env.observation_space, obs, info, reward, truncated)
        if terminated or truncated:
            break
    event(f"ran {scene.integrator.kind}" + (", diverged" if info["diverged"] else ""))
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, scene=scene)
    obs, info = venv.reset(seed=0)
    assert_good_step(venv.observation_space, obs, info)
    reset = np.zeros(2, dtype=bool)
    for a in [*actions, 0.0]:     # one step more than max_beats: the next-step autoreset
        obs, reward, terminated, truncated, info = venv.step(np.array([[a], [-a]]))
        # a reset's failed warm-up beat is diverged without truncating (that comes at the next step)
        assert_good_step(venv.observation_space, obs, info, reward, truncated | reset)
        reset = terminated | truncated


# -- scene files -----------------------------------------------------------------------------------
BAD_FILES = {
    "directory": None,
    "binary": bytes(range(256)),
    "non-utf8": "description = \"\u00e9t\u00e9\"\n".encode("latin-1"),
    "empty": b"",
    "comments only": b"# nothing\n",
    "invalid TOML": b"[flagellum\nbeads = ",
    "unknown key": b"[flagellum]\nlegs = 3\n",
    "wrong type": b"[flagellum]\nbeads = \"30\"\n",
    "huge": b"#" * (2 << 20),
}


def write(folder: Path, name: str, content) -> Path:
    path = folder / f"{name.replace(' ', '-')}.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    return path


@pytest.mark.bad_input(
    'a directory, binary, non-UTF-8, empty or over-1-MiB scene file, invalid TOML',
    '`load_scene`, `viscogym measure SCENE`, `gym.make(scene=...)`',
    "`SceneError` naming the file (exit 2); errors in a file's keys also name the file",
    section='scenes')
@pytest.mark.parametrize("what", sorted(BAD_FILES))
def test_a_bad_scene_file_is_one_scene_error_and_exit_2(what, tmp_path, capsys):
    """Were IsADirectoryError and UnicodeDecodeError tracebacks; the empty file ran the defaults; a
    huge file was read whole. A file's own errors name the file."""
    path = write(tmp_path, what, BAD_FILES[what])
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err.value, str(path))
    assert cli.main(["measure", str(path)]) == 2
    out = capsys.readouterr().err
    assert out.count("\n") == 1 and str(path) in out


@settings(FUZZ, max_examples=80)
@given(content=st.one_of(st.binary(max_size=60), st.text(max_size=60).map(str.encode),
                         st.lists(st.sampled_from(["[flagellum]", "[run]", "beads = 10", "beats = 0", "x = 1",
                                                   "kind = 'verlet'", "= =", "[[a]]", "mass = 1e-300", "\x00"]),
                                  max_size=4).map(lambda lines: "\n".join(lines).encode())))
def test_any_scene_file_content_loads_or_is_one_scene_error(content):
    with tempfile.TemporaryDirectory() as folder:
        path = write(Path(folder), "fuzz", content)
        try:
            scene = load_scene(path)
        except SceneError as err:
            assert_one_line(err, str(path), "invalid scene")
        else:
            assert_finite_scene(scene)


@settings(FUZZ, max_examples=60)
@given(name=st.one_of(st.text(max_size=30), st.text(min_size=300, max_size=400), WILD,
                      st.sampled_from(["/", ".", "/dev/null", "/dev/zero", "viscotaxis.toml", "a\x00b"])))
@example(name="a" * 5000)      # was OSError: File name too long
@example(name=5)               # was TypeError: expected str, bytes or os.PathLike object
def test_any_scene_name_resolves_or_is_one_scene_error(name):
    try:
        scene = load_scene(name)
    except SceneError as err:
        assert_one_line(err, "scene")
    else:
        assert_finite_scene(scene)


TOML_VALUES = ["0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "true", "'x'", "[1, 2]", "{a = 1}", "10000000",
               "1e7", "3.0", "2000", "\"verlet\"", "'exponential'", "100", "0.1", ""]


@settings(FUZZ, max_examples=40)
@given(items=st.lists(st.tuples(st.sampled_from(SECTION_KEYS), st.one_of(st.sampled_from(TOML_VALUES),
                                                                           st.text(max_size=8))), max_size=3))
@example(items=[("integrator.kind", "'verlet'"), ("flagellum.mass", "1e-300")])   # refused, not run for ages
@example(items=[("flagellum.sp4", "1e-300")])                                     # SimulationDiverged: exit 2
def test_the_measure_command_exits_0_or_2_with_one_line(items):
    """``viscogym measure viscotaxis --set ...`` (a short run unless the fuzzed keys say otherwise):
    status 0, or 2 with one error line naming a key; runs beyond this file's budget are skipped."""
    argv = ["measure", "viscotaxis", "--json", "--set", "flagellum.beads=10", "--set", "run.beats=3",
            "--set", "run.transient=1", *(a for k, v in items for a in ("--set", f"{k}={v}"))]
    try:
        scene = load_scene("viscotaxis", argv[4::2])
    except SceneError:
        scene = None
    if scene is not None and beat_work(scene) * scene.run.beats > RUN_BUDGET[scene.integrator.kind]:
        return
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = cli.main(argv)
    lines = err.getvalue().splitlines()
    errors = [line for line in lines if line.startswith("viscogym measure: error: ")]
    assert status in (0, 2) and len(errors) == (status == 2) and all("warning" in line for line in lines
                                                                      if line not in errors), lines
    if status == 2:
        assert any(name in errors[0] for name in ("override", "diverged", *(k for k, _ in items))), errors


# -- the single environment ------------------------------------------------------------------------
_ENVS = {}


def env_for(kind: str):
    """One environment per kind, made once (hypothesis reuses it across examples)."""
    if kind not in _ENVS:
        if kind == "single":
            _ENVS[kind] = gym.make("Viscotaxis-v0", **SMALL)
        elif kind == "exponential":
            _ENVS[kind] = gym.make("ViscotaxisRandomGradient-v0", overrides={"field.kind": "exponential",
                                                                             "field.alpha": 1.0}, **SMALL)
        else:
            _ENVS[kind] = gym.make_vec("Viscotaxis-v0", num_envs=3, **SMALL)
    return _ENVS[kind]


DTYPES = [np.float16, np.float32, np.float64, np.longdouble, np.int8, np.int64, np.uint64, np.bool_,
          np.complex64, np.complex128, np.str_, np.object_]


def action_arrays(n):
    shapes = st.sampled_from([(), (1,), (n,), (n, 1), (1, n), (0,), (2, n), (n + 1,)])
    return st.one_of(
        hnp.arrays(st.sampled_from([d for d in DTYPES if d not in (np.str_, np.object_)]), shapes),
        hnp.arrays(np.float64, shapes, elements=st.sampled_from([0.5, -1e300, 1e300, math.nan, math.inf, 5e-324])),
        WILD, st.lists(WILD, min_size=n, max_size=n), st.just(np.array(["0.5"] * n)),
        st.just(np.array([None] * n, dtype=object)), st.just([[0.1]] * n), st.just([[0.1], [0.1, 0.2]]))


def good_actions(actions, n) -> bool:
    try:
        a = np.asarray(actions)
    except (TypeError, ValueError):
        return False
    if a.dtype.kind not in "iuf" or a.size != n:
        return False
    with np.errstate(over="ignore"):
        return bool(np.all(np.isfinite(a.astype(np.float64))))


@pytest.mark.bad_input(
    'actions that are not real numbers (strings, booleans, objects, `10**400`) or not one per '
    'environment',
    '`step(action)`',
    '`ValueError` ("actions must be real numbers" / "actions of shape ...: expected n number(s)")',
    section='scenes',
    also=('tests/reliability/test_fuzz.py::test_any_vector_actions_step_finite_or_are_refused_in_one_line',))
@settings(FUZZ, max_examples=200)
@given(action=action_arrays(1))
@example(action="abc")            # was ValueError: could not convert string to float (no parameter named)
@example(action=[1, 2])           # was ValueError: cannot reshape array of size 2 into shape (1,)
@example(action=10**400)          # was OverflowError: int too large to convert to float
@example(action={"a": 1})         # was TypeError: float() argument must be ... not 'dict'
@example(action=np.array(["0.5"]))   # was silently parsed as 0.5
@example(action=np.array([True]))    # was silently 1.0
@example(action=np.array([1e300]))
def test_any_action_steps_finite_or_is_refused_in_one_line(action):
    env = env_for("single")
    env.reset(seed=0)
    if good_actions(action, 1):
        obs, reward, _, truncated, info = env.step(action)
        assert_good_step(env.observation_space, obs, info, reward, truncated)
    else:
        with pytest.raises(ValueError) as err:
            env.step(action)
        assert_one_line(err.value, "actions")


SEEDS = st.one_of(st.none(), st.integers(-2**70, 2**200), st.integers(-2**63, 2**63 - 1).map(np.int64),
                  st.integers(0, 2**64 - 1).map(np.uint64), st.integers(0, 255).map(np.uint8),
                  st.floats(), st.text(max_size=5), st.booleans(), st.lists(st.integers(0, 9), max_size=4),
                  st.just(np.bool_(True)))


def good_seed(seed) -> bool:
    return seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_))
                            and seed >= 0)


@pytest.mark.bad_input(
    'seeds that are not non-negative integers (`-1`, `2.0`, `"x"`, `True`)',
    "`reset(seed=...)`, also each element of a vector env's seed list",
    '`TypeError` / `ValueError` naming `seed` (or `seed[i]`)',
    section='scenes',
    also=('tests/reliability/test_fuzz.py::test_any_vector_seed_and_options_reset_finite_or_one_line',))
@settings(FUZZ, max_examples=80)
@given(seed=SEEDS)
@example(seed=-1)                 # was gymnasium.error.Error (not a ValueError)
@example(seed=2.0)                # was gymnasium.error.Error (not a TypeError)
@example(seed=True)               # was silently seed 1
@example(seed=np.int64(5))
@example(seed=2**200)
def test_any_seed_resets_reproducibly_or_is_refused_in_one_line(seed):
    env = env_for("single")
    if good_seed(seed):
        obs, info = env.reset(seed=seed)
        assert_good_step(env.observation_space, obs, info)
        if seed is not None:
            again, _ = env.reset(seed=int(seed))
            assert np.array_equal(obs, again)
    else:
        with pytest.raises((TypeError, ValueError)) as err:
            env.reset(seed=seed)
        assert_one_line(err.value, "seed")


def option_values(num):
    return st.one_of(WILD, hnp.arrays(np.float64, st.sampled_from([(), (1,), (2,), (num,), (num, 2), (3, 3)]),
                                      elements=st.floats(-2e6, 2e6)),
                     st.sampled_from([(0.0, 1000.0), (0.0, 19.0), (1e20, 0.0), "north", True, 1e6, -100.0]))


def option_dicts(num):
    keys = st.one_of(st.sampled_from([*RESET_OPTIONS, "reset_mask"]), st.text(max_size=5), st.integers(0, 3))
    return st.one_of(st.none(), st.dictionaries(keys, option_values(num), max_size=3), WILD)


@settings(FUZZ, max_examples=150)
@given(kind=st.sampled_from(["single", "exponential"]), options=option_dicts(1))
@example(kind="single", options=5)                   # was TypeError: 'int' object is not iterable
@example(kind="single", options={1: 2, "a": 3})      # was TypeError: '<' not supported between str and int
@example(kind="single", options={"theta": "1.0"})    # was silently parsed as 1.0
@example(kind="single", options={"position": [1, "2"]})
@example(kind="single", options={"theta": 10**400})  # was a 400-digit message
@example(kind="exponential", options={"position": (0.0, 1000.0)})
def test_any_reset_options_reset_finite_or_are_refused_in_one_line(kind, options):
    env = env_for(kind)
    try:
        obs, info = env.reset(seed=0, options=options)
    except ValueError as err:
        assert_one_line(err, "reset option")
    else:
        assert_good_step(env.observation_space, obs, info)
        assert options is None or isinstance(options, dict)


# -- gym.make / gym.make_vec keywords --------------------------------------------------------------
def arg_values(name):
    if name in SHORTCUTS:
        return values_for(SHORTCUTS[name])
    if name == "render_mode":   # strings only: gym.make calls render_mode.endswith (see below); "human"
        # needs pygame (gym.make's HumanRendering wrapper around rgb_array)
        return st.one_of(st.none(), st.text(max_size=10).filter(lambda m: m != "human"),
                         st.sampled_from(["rgb_array", "rgb_array_list"]))
    return st.one_of(WILD, st.sampled_from({
        "scene": ["viscotaxis", "viscotaxis-paper", "nope", "/", "", Path("envs/viscotaxis.toml")],
        "render_size": [64, 400, 63, 65, 4096, 4098, 400.0],
        "overrides": [{"flagellum.beads": 8}, ["run.beats=5"], "flagellum.beads=8", {"x": 1}],
        "num_envs": [1, 2, 0, -1, 2.0, 10**9, np.int64(2)],
        "max_episode_steps": [1, 5, 0, -3, 2.5, None],
    }.get(name, [None])))


def make_kwargs(names):
    """One to three of the keywords ``names``, each with a value for it."""
    return st.lists(st.one_of([st.tuples(st.just(n), arg_values(n)) for n in names]), min_size=1, max_size=3).map(dict)


def names_in(kwargs):
    """The names a refusal of ``kwargs`` may give: the keywords, their scene keys, the override keys."""
    out = []
    for k, v in kwargs.items():
        out += [k, SHORTCUTS.get(k, k)]
        if k == "max_episode_steps":
            out.append("env.max_beats")
        if k == "overrides":
            items = v if isinstance(v, dict) else [v] if isinstance(v, str) else v if isinstance(v, list) else []
            out += ["override", *(str(i).partition("=")[0].strip() for i in items)]
    return out


def run_briefly(env, vector: bool):
    """reset and two steps, when a beat is cheap enough to run here."""
    scene = env.unwrapped.scene
    if beat_work(scene) * (env.num_envs if vector else 1) > RUN_BUDGET[scene.integrator.kind]:
        event("built, too long to run here")
        return
    event("ran")
    obs, info = env.reset(seed=1)
    space = env.observation_space
    assert_good_step(space, obs, info)
    for action in (env.action_space.sample(), env.action_space.sample()):
        obs, reward, _, truncated, info = env.step(action)
        assert_good_step(space, obs, info, reward, truncated)


@settings(FUZZ, max_examples=80)
@given(env_id=st.sampled_from(sorted(ENVIRONMENTS)), kwargs=make_kwargs(ENV_ARGS))
@example(env_id="Viscotaxis-v0", kwargs={"render_size": 10**6, "render_mode": "rgb_array"})  # 1e12-pixel frames
@example(env_id="Viscotaxis-v0", kwargs={"render_size": "x"})      # was accepted
@example(env_id="Viscotaxis-v0", kwargs={"scene": 5})              # was TypeError from pathlib
@example(env_id="Viscotaxis-v0", kwargs={"scene": "/"})            # was IsADirectoryError
@example(env_id="Viscotaxis-v0", kwargs={"overrides": 5})          # was TypeError: not iterable
@example(env_id="Viscotaxis-v0", kwargs={"steps_per_beat": 10_000_000})   # would run minutes per step
def test_any_make_keywords_give_a_working_env_or_one_line(env_id, kwargs):
    kwargs = {**SMALL, **kwargs}
    try:
        env = gym.make(env_id, disable_env_checker=True, **kwargs)
    except (SceneError, ValueError, TypeError) as err:
        event("refused")
        assert_one_line(err, *names_in(kwargs))
        return
    run_briefly(env, vector=False)


@pytest.mark.parametrize("render_mode", [0, ["rgb_array"], np.array(["rgb_array", "x"]), "human"])
def test_a_bad_render_mode_is_one_value_error(render_mode):
    """Direct construction (gym.make raises AttributeError from its own ``render_mode.endswith``
    for a non-string before the environment sees it; gymnasium's, not ours)."""
    for make in (lambda: ViscotaxisEnv(render_mode=render_mode, **SMALL),
                 lambda: gym.make_vec("Viscotaxis-v0", num_envs=2, render_mode=render_mode, **SMALL)):
        with pytest.raises(ValueError) as err:
            make()
        assert_one_line(err.value, "render_mode")


@pytest.mark.bad_input(
    '`num_envs`, `render_size`, `render_mode` of the wrong type or range',
    '`gym.make`, `gym.make_vec`',
    '`TypeError` / `ValueError` naming the argument and the allowed range',
    section='scenes',
    also=('tests/reliability/test_fuzz.py::test_any_make_keywords_give_a_working_env_or_one_line', 'tests/reliability/test_fuzz.py::test_a_bad_render_mode_is_one_value_error'))
@settings(FUZZ, max_examples=60)
@given(kwargs=make_kwargs(VEC_ARGS))
@example(kwargs={"num_envs": 10**9})       # was a MemoryError / a kill
@example(kwargs={"num_envs": "2"})         # was TypeError: '<' not supported between str and int
@example(kwargs={"num_envs": 2.0})         # was TypeError: 'float' object cannot be interpreted as an integer
@example(kwargs={"num_envs": 100_000})     # hours per step: refused by the beat work limit
def test_any_make_vec_keywords_give_a_working_env_or_one_line(kwargs):
    kwargs = {**SMALL, "num_envs": 2, **kwargs}
    num_envs = kwargs.pop("num_envs")
    try:
        env = gym.make_vec("Viscotaxis-v0", num_envs=num_envs, **kwargs)
    except (SceneError, ValueError, TypeError) as err:
        event("refused")
        assert_one_line(err, "num_envs", *names_in(kwargs))
        return
    run_briefly(env, vector=True)


# -- the vector environment ------------------------------------------------------------------------
@settings(FUZZ, max_examples=120)
@given(actions=action_arrays(3))
@example(actions=10**400)                           # was OverflowError
@example(actions=np.zeros((3, 1), dtype=bool))      # was silently 0.0
@example(actions=np.array([[1.0], [np.nan], [0.0]]))
def test_any_vector_actions_step_finite_or_are_refused_in_one_line(actions):
    env = env_for("vector")
    env.reset(seed=0)
    if good_actions(actions, 3):
        obs, reward, _, truncated, info = env.step(actions)
        assert_good_step(env.observation_space, obs, info, reward, truncated)
    else:
        with pytest.raises(ValueError) as err:
            env.step(actions)
        assert_one_line(err.value, "actions")


@settings(FUZZ, max_examples=80)
@given(seed=st.one_of(SEEDS, st.lists(SEEDS, min_size=3, max_size=3)), options=option_dicts(3))
@example(seed=2.0, options=None)           # was TypeError: 'float' object is not iterable
@example(seed="abc", options=None)         # was gymnasium.error.Error, seeded from the letters
@example(seed=[0, -1, 2], options=None)    # was gymnasium.error.Error
@example(seed=0, options=5)                # was TypeError: 'int' object is not iterable
@example(seed=0, options={"position": np.zeros((3, 2)), "theta": [0.0, 1.0, 2.0]})
def test_any_vector_seed_and_options_reset_finite_or_one_line(seed, options):
    env = env_for("vector")
    try:
        obs, info = env.reset(seed=seed, options=options)
    except (TypeError, ValueError) as err:
        assert_one_line(err, "seed", "reset option", "reset_mask")
    else:
        assert_good_step(env.observation_space, obs, info)
        seeds = seed if isinstance(seed, list) else [seed]
        assert all(good_seed(s) for s in seeds)
