"""Bad input gets one clear line naming the parameter and the allowed range (findings of the
reliability review, each pinned here)."""
import gymnasium as gym
import numpy as np
import pytest

import viscogym  # noqa: F401  (registers the ids)
from viscogym import cli
from viscogym.simulation import SceneError, load_scene
from viscogym.simulation.scene import LOG_ETA_LIMIT

SMALL = {"beads": 10, "max_beats": 3}


@pytest.mark.bad_input(
    'a string for a number (`beads = "30"`), `1` or `"yes"` for a boolean, `30.0` for a count',
    'scene file, overrides',
    '`SceneError` ("Input should be a valid integer / boolean"): nothing is coerced silently',
    section='scenes')
@pytest.mark.bad_input(
    'NaN or infinity',
    'scene file, overrides',
    '`SceneError`: "Input should be a finite number"',
    section='scenes')
@pytest.mark.bad_input(
    'a wavelength the chain cannot resolve (lambda < 4 b)',
    '`flagellum.wavelength`',
    '`SceneError` with the smallest allowed wavelength for that N',
    section='scenes')
@pytest.mark.parametrize("override, words", [
    ({"flagellum.beads": "30"}, ["flagellum.beads", "valid integer"]),          # no silent str -> int
    ({"flagellum.beads": 30.0}, ["flagellum.beads", "valid integer"]),
    ({"env.random_theta": "yes"}, ["env.random_theta", "valid boolean"]),       # no "yes" -> True
    ({"env.random_theta": 1}, ["env.random_theta", "valid boolean"]),
    ({"flagellum.amplitude": float("nan")}, ["flagellum.amplitude", "finite"]),  # not "<= 40"
    ({"field.alpha": float("inf")}, ["field.alpha", "finite"]),
    ({"flagellum.wavelength": 0.01}, ["flagellum.wavelength", "does not resolve", ">= 4 b"]),
    ({"field.kind": "exponential", "field.alpha": 1.0, "initial.y": 600.0}, ["ln(eta/eta0) = 600", "[-15, 15]"]),
])
def test_bad_scene_values_are_one_line_errors(override, words):
    with pytest.raises(SceneError) as exc:
        load_scene("viscotaxis", override)
    message = str(exc.value)
    assert "\n" not in message
    for word in words:
        assert word in message


@pytest.mark.bad_input(
    'overrides that are neither a dict nor `section.key=value` strings',
    '`overrides=`',
    '`SceneError`; one string is taken as one override',
    section='scenes')
def test_numpy_scalars_are_numbers_and_a_string_override_is_one_override():
    assert load_scene("viscotaxis", {"flagellum.beads": np.int64(12)}).flagellum.beads == 12
    assert load_scene("viscotaxis", "flagellum.beads=12").flagellum.beads == 12
    with pytest.raises(SceneError, match="expected a dict"):
        load_scene("viscotaxis", [3])


@pytest.mark.bad_input(
    'a `--set` value with a line break or another control character (`run.beats=2\\nrun.transient=1` '
    'used to set both keys silently), an empty key',
    '`--set` of `viscogym` and `baselines.train`, `overrides=` strings',
    'one line naming the override: set each key with its own `--set`, exit 2',
    section='scenes')
@pytest.mark.parametrize("item, words", [
    ("run.beats=2\nrun.transient=1", ["control character '\\n'", "its own override"]),   # used to set both keys
    ("run.beats=2\rx", ["control character '\\r'"]),
    ("run.beats=2\x00", ["control character '\\x00'"]),
    ("=3", ["override '=3'", "expected key=value"]),
    ("run.beats", ["expected key=value"]),
])
def test_an_override_is_one_line_of_one_key(item, words):
    """A `--set` value holding a line break would be read as a second TOML line: refused, one line."""
    with pytest.raises(SceneError) as exc:
        load_scene("viscotaxis", [item])
    message = str(exc.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_measure_refuses_a_start_beyond_the_viscosity_range(capsys):
    status = cli.main(["measure", "viscotaxis", "--set", "field.kind='exponential'", "--set", "field.alpha=1.0",
                       "--set", "initial.y=600.0"])
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "initial.x, initial.y" in err


@pytest.mark.bad_input(
    'reset options of the wrong shape or type (`position = 1.0`, `theta = "north"`), non-finite or '
    'beyond the limits (|position| <= 1e6 L, |theta|, |direction| <= 100 rad), unknown keys',
    '`reset(options=...)`',
    '`ValueError` naming the option and the expected shape or range',
    section='scenes',
    also=('tests/reliability/test_fuzz.py::test_any_reset_options_reset_finite_or_are_refused_in_one_line',))
@pytest.mark.parametrize("options, words", [
    ({"position": 1.0}, ["'position'", "(x, y)"]),                  # was an IndexError
    ({"position": (1e20, 0.0)}, ["'position'", "1e+06"]),           # was a misleading Newton failure
    ({"theta": "north"}, ["'theta'", "real numbers"]),
    ({"theta": float("nan")}, ["'theta'", "finite"]),
    ({"speed": 1.0}, ["unknown", "theta, position, direction"]),
])
def test_bad_reset_options_are_one_line_errors(options, words):
    env = gym.make("Viscotaxis-v0", **SMALL)
    with pytest.raises(ValueError) as exc:
        env.reset(seed=0, options=options)
    for word in words:
        assert word in str(exc.value)



@pytest.mark.bad_input(
    "reset option `direction` in an env whose field has no gradient direction (a landscape, a uniform field)",
    "`reset(options=...)`",
    "`ValueError` naming the option and the ones allowed (it was ignored)",
    section="scenes")
def test_a_gradient_direction_is_refused_where_the_field_has_none():
    for env in (gym.make("ViscotaxisLandscape-v0", **SMALL), gym.make("Viscotaxis-v0", overrides={"field.kind": "uniform"},
                                                                     **SMALL)):
        with pytest.raises(ValueError, match="reset option 'direction': a (grid|uniform) field has no gradient"):
            env.reset(seed=0, options={"direction": 1.0})
        env.reset(seed=0, options={"theta": 1.0})


@pytest.mark.bad_input(
    'a start where |ln eta / eta0| > 15 (exponential field far from the origin)',
    '`initial.x/y`, reset `position`',
    '`SceneError` / `ValueError` naming ln eta there and the range [-15, 15] (a run stops at 20, see '
    'numerics.md)',
    section='scenes',
    also=('tests/reliability/test_bad_input.py::test_bad_scene_values_are_one_line_errors', 'tests/reliability/test_bad_input.py::test_measure_refuses_a_start_beyond_the_viscosity_range'))
def test_a_start_beyond_the_viscosity_range_is_refused_at_reset():
    env = gym.make("Viscotaxis-v0", overrides={"field.kind": "exponential", "field.alpha": 1.0}, **SMALL)
    with pytest.raises(ValueError, match=r"ln\(eta/eta0\) = 1000"):
        env.reset(seed=0, options={"position": (0.0, 1000.0)})
    obs, info = env.reset(seed=0, options={"position": (0.0, LOG_ETA_LIMIT - 1.0)})   # inside: fine
    assert np.all(np.isfinite(obs)) and np.isfinite(info["eta"])


@pytest.mark.bad_input(
    'complex or non-finite actions',
    '`step(action)`',
    '`ValueError` ("actions must be real numbers" / "must be finite")',
    section='scenes')
def test_complex_actions_are_refused_not_truncated():
    env = gym.make("Viscotaxis-v0", **SMALL)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        env.unwrapped.step(np.array([0.5 + 1j]))
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, **SMALL)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        venv.step(np.array([[0.5 + 1j], [0.0]]))


@pytest.mark.bad_input(
    'numpy integer seeds',
    '`reset(seed=np.int64(5))`',
    'accepted, the same as `seed=5` (single and vector env alike)',
    section='scenes')
def test_numpy_integer_seeds_work_in_the_single_env_as_in_the_vector_env():
    single = gym.make("Viscotaxis-v0", **SMALL)
    a, _ = single.reset(seed=np.int64(5))
    b, _ = single.reset(seed=5)
    venv = gym.make_vec("Viscotaxis-v0", num_envs=1, **SMALL)
    c, _ = venv.reset(seed=np.int64(5))
    assert np.array_equal(a, b) and np.array_equal(a, c[0])


@pytest.mark.bad_input(
    '`passive --angles 0`, `--beats` below `--transient + 2` (also `measure` with `run.beats` below `run.transient + 2`), a zero gradient',
    'CLI',
    'exit 2 with the allowed values',
    section='commands')
@pytest.mark.parametrize("argv, words", [
    (["passive", "--angles", "0"], ["--angles = 0", "allowed 1 to 4096"]),                          # was ZeroDivisionError
    (["passive", "--beats", "0", "--transient", "50"], ["--beats = 0", "transient + 2"]),  # was ValueError
    (["passive", "--alphas", "0"], ["--alphas", "non-zero"]),
    (["bench", "--beats", "5"], ["--beats", "bench env"]),
    (["measure", "viscotaxis", "--no-error", "--set", "run.beats=3", "--set", "run.transient=2"],
     ["run.beats = 3, run.transient = 2", "run.beats >= run.transient + 2 = 4"]),              # was all null, exit 0
])
def test_bad_command_options_are_one_line_errors_with_status_2(argv, words, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    for word in words:
        assert word in err


@pytest.mark.slow
def test_ctrl_c_stops_a_long_measure_within_seconds_with_status_130():
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "viscogym", "measure", "viscotaxis", "--set",
                             "run.beats=1000000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(8.0)                      # past the imports and the kernel load, well inside the run
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    out, err = proc.communicate(timeout=60)
    # the run advances in chunks of about half a second of one core; 15 s allows a loaded machine
    assert time.monotonic() - t0 < 15.0
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "viscogym measure: interrupted"


@pytest.mark.slow
def test_ctrl_c_stops_a_large_calibration_within_seconds_and_writes_no_table(tmp_path):
    """The review's case, calibrate --c0 201 --sigma 40 (6.2 s to stop then): a Ctrl-C inside the
    run ends it with status 130 and one line, and leaves no table nor a partial one."""
    import signal
    import subprocess
    import sys
    import time

    out_file = tmp_path / "t.json"
    proc = subprocess.Popen([sys.executable, "-m", "viscogym", "calibrate", "viscotaxis", "--out", str(out_file),
                             "--c0", "201", "--sigma", "40", "--steps", "64"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(10.0)                     # past the imports and the first nodes
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    out, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 15.0  # measured 1.5 s beside a training; 15 s allows a loaded machine
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "viscogym calibrate: interrupted"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.bad_input(
    'a measurement whose beat series would exceed 2 GiB',
    '`run.beats` x swimmers',
    '`SceneError` with the estimate and the largest allowed `run.beats`',
    section='runs')
def test_a_measurement_beyond_the_memory_limit_is_refused_with_the_estimate():
    from viscogym.analysis.measure import MEMORY_LIMIT, measure

    beats = MEMORY_LIMIT // 24 + 1
    if beats <= 10_000_000:                   # within the schema's range: the memory check decides
        with pytest.raises(SceneError, match=r"GiB of beat series, above the limit"):
            measure(load_scene("viscotaxis", {"run.beats": int(beats)}))
    else:
        with pytest.raises(SceneError, match="run.beats"):
            load_scene("viscotaxis", {"run.beats": int(beats)})


@pytest.mark.bad_input(
    "`Swimmers(scene, batch=...)` of 0, -2, 2.7, `'3'`, `True` or 10**8 swimmers; `reset` with another "
    "number of angles or centres than swimmers reset, or non-finite ones; `advance(-1)`, `advance(2.5)`, "
    "`advance(10**9)`, a mask of another shape or type",
    "`viscogym.simulation.Swimmers`, `OrientationSwimmers`",
    "`SceneError` / `ValueError` naming `batch`, `theta`, `xy`, `beats` or `mask` and what is expected (one rod for four "
    "swimmers used to give NaN samples and then a segmentation fault)",
    section="scenes")
@pytest.mark.parametrize("model", ["bead-chain", "spp"])
def test_swimmers_refuse_a_bad_batch_and_a_reset_of_the_wrong_shape(model):
    from viscogym.simulation.orientation import make_swimmers

    scene = load_scene("viscotaxis", {"model.kind": model})
    for batch in (0, -2, 2.7, "3", True, 10 ** 8):
        with pytest.raises(SceneError, match="batch = .*: expected a whole number of swimmers"):
            make_swimmers(scene, batch)
    sw = make_swimmers(scene, 4)
    for theta, xy, words in ((np.zeros(1), np.zeros((1, 2)), "theta of shape (1,); expected (4,)"),
                             (np.zeros(4), np.zeros((3, 2)), "xy of shape (3, 2); expected (4, 2)"),
                             (np.zeros(4), np.full((4, 2), np.nan), "must be finite")):
        with pytest.raises(ValueError) as err:
            sw.reset(theta, xy)
        assert words in str(err.value) and "\n" not in str(err.value)
    sw.reset(np.zeros(2), np.zeros((2, 2)), which=np.array([True, False, True, False]))   # a mask: 2 of 4
    for beats, mask, words in ((-1, None, "beats = -1; expected a whole number of beats >= 1"),
                               (2.5, None, "beats = 2.5; expected a whole number"),
                               (10 ** 9, None, "would take"),
                               (1, np.array([True]), "mask of bool (1,); expected bool (4,)"),
                               (1, np.ones(4), "mask of float64 (4,)")):
        with pytest.raises(ValueError) as err:
            sw.advance(beats, mask=mask)
        assert words in str(err.value) and "\n" not in str(err.value), str(err.value)


@pytest.mark.bad_input(
    "`target_eta` at or below eta at the start (0.5 where the start has eta0) or at or below `min_eta`",
    "`gym.make(id, target_eta=...)`, `env.target_eta`",
    "`SceneError` naming `env.target_eta` and the allowed range (every episode used to end after one beat)",
    section="scenes")
def test_a_target_that_every_episode_starts_at_is_refused():
    with pytest.raises(SceneError) as err:
        gym.make("Viscotaxis-v0", target_eta=0.5, **SMALL)
    assert "env.target_eta = 0.5: at or below eta / eta0 = 1 at the start (0, 0)" in str(err.value)
    with pytest.raises(SceneError) as err:
        gym.make("Viscotaxis-v0", target_eta=0.01, min_eta=0.05, **SMALL)
    assert "env.target_eta = 0.01: at or below env.min_eta = 0.05" in str(err.value)
    with pytest.raises(SceneError, match="env.target_eta = 1.2: at or below eta / eta0 = 1.492"):
        gym.make("Viscotaxis-v0", target_eta=1.2, overrides={"initial.y": 1.0}, **SMALL)     # exp(0.4 x 1) = 1.49
    gym.make("Viscotaxis-v0", target_eta=1.2, **SMALL).reset(seed=0)


@pytest.mark.bad_input(
    "`max_episode_steps` and `max_beats` with different numbers",
    "`gym.make_vec(id, ...)`",
    "`ValueError` naming both (one of them used to be dropped without a word)",
    section="scenes")
def test_two_different_episode_lengths_are_refused():
    with pytest.raises(ValueError, match="max_episode_steps = 5 and max_beats = 7: two names"):
        gym.make_vec("Viscotaxis-v0", num_envs=1, max_episode_steps=5, max_beats=7, beads=10)
    venv = gym.make_vec("Viscotaxis-v0", num_envs=1, max_episode_steps=5, max_beats=5, beads=10)
    assert venv.unwrapped.scene.env.max_beats == 5
