"""Training and agent loading under faults (findings of the reliability review, each pinned here):
``--fresh`` and the lock, models and checkpoints loaded without unpickling, a torn checkpoint, bad
arguments. The random kills with resume are in ``tests/reliability/test_train_faults.py``."""
import base64
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402

from baselines import compare  # noqa: E402
from baselines import train as T  # noqa: E402
from baselines.checkpoint import read_tensors  # noqa: E402
from baselines.policies import SB3Agent  # noqa: E402

ENV_ID = "Viscotaxis-v0"
TINY = ["n_envs=2", "n_steps=8", "batch_size=16", "n_epochs=2", "checkpoint_every=32",
        "env_kwargs={max_beats: 12, beads: 10}"]
"""16 timesteps per rollout, a checkpoint every 2 rollouts, episodes of 12 beats (some in flight at
every checkpoint), 10 beads."""
TOTAL = 128


def _env():
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def _tiny_cfg():
    return T.load_config(ENV_ID, overrides=TINY + [f"n_timesteps={TOTAL}"])


def _weights(path):
    """The policy's and the optimizer's tensors of a model zip, flattened (name -> tensor)."""
    t = read_tensors(path, ("policy", "policy.optimizer"))
    out = {f"policy.{k}": v for k, v in t["policy"].items()}
    for i, state in t["policy.optimizer"]["state"].items():
        out.update({f"adam.{i}.{k}": v for k, v in state.items()})
    return out


def assert_same_weights(a, b):
    wa, wb = _weights(a), _weights(b)
    assert wa.keys() == wb.keys()
    for k in wa:
        assert torch.equal(wa[k], wb[k]), k


def _curve(run_dir):
    """progress.csv without its timings (wall_s, beats_per_s), which no rerun can repeat."""
    lines = (Path(run_dir) / "progress.csv").read_text().splitlines()
    return [",".join(line.split(",")[:4]) for line in lines]


class _Touch:
    """Unpickling this creates ``path``: the side effect a crafted model zip would have."""

    def __init__(self, path):
        self.path = Path(path)

    def __reduce__(self):
        return (Path.touch, (self.path,))


def crafted(src: Path, dst: Path, marker: Path) -> Path:
    """A copy of the SB3 zip ``src`` whose ``data`` holds a cloudpickled object that creates ``marker``."""
    import cloudpickle

    evil = {":type:": "<class 'object'>", ":serialized:": base64.b64encode(cloudpickle.dumps(_Touch(marker))).decode()}
    dst.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            content = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                data["evil"] = evil
                content = json.dumps(data).encode()
            zout.writestr(item.filename, content)
    return dst


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """An uninterrupted tiny run (in-process): checkpoints at 32, 64, 96, 128, the last two kept."""
    run_dir = tmp_path_factory.mktemp("uninterrupted") / "run"
    T.train(ENV_ID, 3, _tiny_cfg(), run_dir, progress=False, log=lambda *a: None)
    assert [t for t, _ in T._checkpoints(run_dir)] == [96, 128]
    return run_dir


def _interrupted_copy(finished_run, dest):
    """``finished_run`` as a run killed just after its checkpoint at 96 timesteps (the curve a
    little ahead of it, as a kill leaves it); returns the remaining checkpoint at 96."""
    shutil.copytree(finished_run, dest)
    for name in ("model.zip", "model.json"):
        (dest / name).unlink()
    return dest / "checkpoints" / "ckpt_96.zip"


# ------------------------------------------------------------------------------ loading agents
@pytest.mark.parametrize("env_id", compare.ENVS)
def test_the_safe_loader_acts_bit_for_bit_as_sb3s_loader_on_the_shipped_agents(env_id):
    """The shipped seed0, rebuilt from seed0.json with only policy.pth read, has the weights of
    PPO.load and the same deterministic actions on 300 observations (compare --shipped's guard)."""
    from stable_baselines3 import PPO

    zip_path = compare.SHIPPED_DIR / env_id / "seed0.zip"
    safe = SB3Agent.load(zip_path).model
    ref = PPO.load(str(zip_path), device="cpu")
    assert type(safe.policy) is type(ref.policy) and safe.observation_space == ref.observation_space
    ps, pr = safe.policy.state_dict(), ref.policy.state_dict()
    assert ps.keys() == pr.keys() and all(torch.equal(ps[k], pr[k]) for k in ps)
    space = ref.observation_space
    rng = np.random.default_rng(7)
    obs = np.clip(rng.normal(0.0, 1.0, (300, *space.shape)), space.low, space.high).astype(np.float32)
    a_safe, _ = safe.predict(obs, deterministic=True)
    a_ref, _ = ref.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a_safe, a_ref)
    assert 0.1 < np.mean(np.abs(a_ref) < 1.0)         # not all saturated: the actions say something


@pytest.mark.bad_input(
    "a model zip without the project's `seed<k>.json` / `model.json` beside it (a foreign SB3 zip)",
    '`SB3Agent.load`, `compare --runs`',
    'refused, nothing unpickled; `trust_pickle=True` / `--trust-pickle` loads it with '
    "stable-baselines3's loader, **which runs any code in the file**",
    section='training')
def test_a_crafted_model_zip_runs_no_code_unless_pickles_are_trusted(tmp_path):
    shipped = compare.SHIPPED_DIR / ENV_ID / "seed0.zip"
    marker = tmp_path / "code-ran"
    run = tmp_path / "runs" / ENV_ID / "seed0"
    crafted(shipped, run / "model.zip", marker)
    shutil.copyfile(shipped.with_suffix(".json"), run / "model.json")
    obs = np.random.default_rng(0).normal(size=(50, 3)).astype(np.float32)
    # the safe path (SB3Agent.load, compare --runs): the metadata rebuilds the model, no pickle is read
    agent = compare.load_ppo("ppo seed0", run / "model.zip")
    reference = SB3Agent.load(shipped)
    np.testing.assert_array_equal(agent.model.predict(obs, deterministic=True)[0],
                                  reference.model.predict(obs, deterministic=True)[0])
    assert not marker.exists()
    # a zip without the project's metadata is refused without the opt-in...
    foreign = crafted(shipped, tmp_path / "foreign" / "agent.zip", marker)
    with pytest.raises(ValueError, match="trust_pickle"):
        SB3Agent.load(foreign)
    assert not marker.exists()
    # ...and with it, SB3's loader unpickles the file: the crafted code really runs
    SB3Agent.load(foreign, trust_pickle=True)
    assert marker.exists()


# ------------------------------------------------------------------------------------ resume
def test_resume_from_a_checkpoint_is_bit_exact_and_reads_no_pickle(finished_run, tmp_path, capsys):
    """Resumed at 96 timesteps (the env's episodes in flight), the run ends with the weights, the
    optimizer state and the learning curve of the uninterrupted one; the checkpoint's pickles
    (here a crafted ``data``) are never read."""
    run = tmp_path / "run"
    ckpt = _interrupted_copy(finished_run, run)
    (run / "checkpoints" / "ckpt_128.zip").unlink()
    marker = tmp_path / "code-ran"
    crafted(ckpt, tmp_path / "evil.zip", marker)
    os.replace(tmp_path / "evil.zip", ckpt)
    T.train(ENV_ID, 3, _tiny_cfg(), run, progress=False)
    assert "resuming from ckpt_96.zip at 96 timesteps" in capsys.readouterr().out
    assert_same_weights(run / "model.zip", finished_run / "model.zip")
    assert _curve(run) == _curve(finished_run)
    assert not marker.exists()


def test_a_finished_run_trained_further_equals_a_run_trained_that_long(finished_run, tmp_path):
    """n_timesteps may grow on a finished run (constant learning rate and clip range here): from its
    last checkpoint it goes on exactly as the longer run did."""
    run = tmp_path / "run"
    T.train(ENV_ID, 3, T.load_config(ENV_ID, overrides=TINY + ["n_timesteps=96"]), run, progress=False)
    assert json.loads((run / "model.json").read_text())["timesteps"] == 96
    T.train(ENV_ID, 3, _tiny_cfg(), run, progress=False)
    assert_same_weights(run / "model.zip", finished_run / "model.zip")
    assert _curve(run) == _curve(finished_run)


@pytest.mark.bad_input(
    'a torn or damaged newest checkpoint',
    'resume in `baselines.train`',
    'one warning line naming the file; resumes from the previous checkpoint, bit-exact',
    section='training')
def test_a_torn_newest_checkpoint_falls_back_to_the_previous_one(finished_run, tmp_path, capsys):
    run = tmp_path / "run"
    _interrupted_copy(finished_run, run)
    newest = run / "checkpoints" / "ckpt_128.zip"
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 2])      # torn: half written
    T.train(ENV_ID, 3, _tiny_cfg(), run, progress=False)
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and "warning:" in err and str(newest) in err
    assert "resuming from ckpt_96.zip" in out
    assert_same_weights(run / "model.zip", finished_run / "model.zip")
    assert zipfile.is_zipfile(newest)                   # rewritten whole when the run got there again


# ------------------------------------------------------------------------------ --fresh, lock
LOCK_HOLDER = """
import sys, time
from viscogym.utils.locks import FolderLock
FolderLock(sys.argv[1], "train.lock", what="training").acquire()
print("locked", flush=True)
time.sleep(600)
"""


def _hold_lock(run_dir):
    proc = subprocess.Popen([sys.executable, "-c", LOCK_HOLDER, str(run_dir)], stdout=subprocess.PIPE, text=True,
                            env=_env())
    assert proc.stdout.readline().strip() == "locked"
    return proc


def _fake_run(run_dir):
    """Files as a trainer leaves them (contents do not matter to --fresh)."""
    (run_dir / "checkpoints").mkdir(parents=True)
    for name in ("model.zip", "model.json", "run.json", "progress.csv", "checkpoints/ckpt_16.zip",
                 "checkpoints/ckpt_32.zip", "checkpoints/saving.zip", "progress.csv.tmp"):
        (run_dir / name).write_text("x")
    return sorted(p.relative_to(run_dir) for p in run_dir.rglob("*"))


@pytest.fixture
def restore_signals():
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, handler in saved.items():
        signal.signal(s, handler)


TRAIN_ARGS = ["--env", ENV_ID, "--seed", "3", "--no-progress", "--timesteps", "16"] + \
    [a for kv in TINY for a in ("--set", kv)]


@pytest.mark.bad_input(
    'a second `train` (with or without `--fresh`) on a directory a live trainer holds',
    '`python -m baselines.train`',
    "one line naming the live trainer's pid, exit 2, nothing touched; a killed trainer's lock is "
    'taken over',
    section='training',
    also=('tests/baselines/test_baselines.py::test_training_lock_refuses_a_second_trainer', 'tests/baselines/test_reliability.py::test_fresh_takes_over_a_killed_trainers_lock_and_deletes_only_its_files'))
def test_fresh_never_touches_a_directory_another_process_holds(tmp_path, capsys, restore_signals):
    run = tmp_path / "run"
    _fake_run(run)
    holder = _hold_lock(run)
    files = sorted(p.relative_to(run) for p in run.rglob("*"))
    try:
        assert T.main(["--run-dir", str(run), "--fresh"] + TRAIN_ARGS) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"process {holder.pid} is training here" in err
        assert sorted(p.relative_to(run) for p in run.rglob("*")) == files      # nothing deleted
        assert json.loads((run / "train.lock").read_text())["pid"] == holder.pid
    finally:
        holder.kill()
        holder.wait()


def test_fresh_takes_over_a_killed_trainers_lock_and_deletes_only_its_files(tmp_path, capsys, restore_signals):
    run = tmp_path / "run"
    _fake_run(run)
    holder = _hold_lock(run)
    holder.send_signal(signal.SIGKILL)                 # no chance to clean up: its lock file stays
    holder.wait()
    assert json.loads((run / "train.lock").read_text())["pid"] == holder.pid
    assert T.main(["--run-dir", str(run), "--fresh"] + TRAIN_ARGS) == 0
    assert capsys.readouterr().err == ""
    assert json.loads((run / "model.json").read_text())["timesteps"] == 16
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["ckpt_16.zip"]    # the old ones gone
    assert zipfile.is_zipfile(run / "checkpoints" / "ckpt_16.zip")
    assert not (run / "train.lock").exists() and not (run / "progress.csv.tmp").exists()


@pytest.mark.bad_input(
    '`--fresh` on a directory holding files a trainer did not write',
    '`python -m baselines.train`',
    'refused with one line naming a foreign file, exit 2, nothing deleted',
    section='training')
def test_fresh_refuses_a_directory_that_is_not_a_run_directory(tmp_path, capsys, restore_signals):
    for i, extra in enumerate(("notes.txt", "checkpoints/best.zip", "data/")):
        run = tmp_path / str(i) / "run"
        _fake_run(run)
        if extra.endswith("/"):
            (run / extra).mkdir()
        else:
            (run / extra).write_text("mine")
        files = sorted(p.relative_to(run) for p in run.rglob("*"))
        assert T.main(["--run-dir", str(run), "--fresh"] + TRAIN_ARGS) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not a run directory" in err and extra.rstrip("/") in err
        assert sorted(p.relative_to(run) for p in run.rglob("*")) == files


# ----------------------------------------------------------------------------- bad arguments
@pytest.mark.bad_input(
    '`--timesteps -5` (or `nan`, `2.5`), `--set n_envs=0`, `--seed -1`',
    '`python -m baselines.train`',
    'refused before anything is written: one line naming the parameter and what is allowed, exit 2',
    section='training')
@pytest.mark.bad_input(
    '`--env Nope-v0`, a missing `--config`, an algorithm without its hyperparameter file',
    '`python -m baselines.train`',
    'one line listing the allowed ids or the missing file, exit 2, nothing written',
    section='training')
@pytest.mark.parametrize("argv, words", [
    (["--timesteps", "-5"], ["--timesteps -5", "positive whole number"]),
    (["--env", "Nope-v0"], ["--env Nope-v0", "Viscotaxis-v0, ViscotaxisRandomGradient-v0"]),
])
def test_bad_arguments_exit_2_with_one_line_before_writing_anything(tmp_path, argv, words):
    res = subprocess.run([sys.executable, "-m", "baselines.train", "--no-progress", *argv], cwd=tmp_path,
                         env=_env(), capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1, res.stderr
    for word in words:
        assert word in res.stderr
    assert list(tmp_path.iterdir()) == []              # no runs/ folder, no run.json, no model.json


@pytest.mark.bad_input(
    '`--set gamma=.nan`, `learning_rate=lin_abc`, `learning_rate=-1`, `policy_kwargs={activation_fn: '
    'sigmoid}`, `policy=Foo`, `bogus_key=1`, `batch_size=1`, `batch_size` above `n_steps x n_envs`, a `--ship` '
    'folder that cannot be written, a hyperparameter file with a key given twice or a tab indent',
    '`python -m baselines.train`',
    'one line naming the key and the allowed values, exit 2; nothing written (no run directory)',
    section='training')
@pytest.mark.parametrize("argv, words", [
    (["--timesteps", "nan"], ["--timesteps nan"]),
    (["--timesteps", "2.5"], ["--timesteps 2.5"]),
    (["--seed", "-1"], ["--seed -1", "4294967295"]),
    (["--seed", "x"], ["--seed", "invalid int"]),
    (["--config", "missing.yml"], ["--config missing.yml", "no hyperparameter file"]),
    (["--algo", "recurrent_ppo"], ["--algo", "invalid choice: 'recurrent_ppo'", "ppo_lstm"]),
    (["--algo", "ppo_lstm", "--env", "Viscotaxis-v0"], ["--env Viscotaxis-v0", "ppo_lstm.yml",
                                                        "allowed: ViscotaxisEgocentric-v0"]),
    (["--set", "n_envs=0"], ["n_envs = 0", "positive whole number"]),
    (["--set", "env_kwargs={beads: many}"], ["env_kwargs", "flagellum.beads"]),
    (["--run-dir", "afile"], ["--run-dir afile", "is a file"]),
    (["--set", "gamma=.nan"], ["gamma = nan", "(0, 1]"]),
    (["--set", "learning_rate=lin_abc"], ["learning_rate = 'lin_abc'", "lin_<number>"]),
    (["--set", "learning_rate=-1"], ["learning_rate = -1", "(0, 1]"]),
    (["--set", "policy_kwargs={activation_fn: sigmoid}"], ["activation_fn = 'sigmoid'", "tanh, relu, elu"]),
    (["--set", "policy=Foo"], ["policy = 'Foo'", "MlpPolicy"]),
    (["--set", "bogus_key=1"], ["bogus_key: not a key of PPO", "n_steps"]),
    (["--set", "batch_size=1"], ["AssertionError", "batch_size` must be greater than 1"]),
    (["--set", "gamma=0.9\nn_envs=2"], ["--set 'gamma=0.9\\nn_envs=2'", "control character '\\n'", "one line"]),
    (["--set", "n_epochs=1000000000"], ["n_epochs = 1000000000", "less than or equal to 1000"]),
    (["--set", "frame_stack=1000000"], ["frame_stack = 1000000", "less than or equal to 64"]),
    (["--set", "torch_threads=5000"], ["torch_threads = 5000", "less than or equal to 64"]),
    (["--set", "n_steps=1000000"], ["n_steps x n_envs = 1000000 x 64", "4,194,304 transitions per rollout"]),
    (["--set", "n_timesteps=64"], ["n_steps x n_envs = 64 x 64", "at most n_timesteps (64)"]),
    (["--set", "policy_kwargs={net_arch: [100000, 100000]}"], ["net_arch", "layer width 100000", "1 to 4096"]),
    (["--set", "policy_kwargs={net_arch: &a [64], extra: *a}"], ["--set policy_kwargs", "YAML alias (*a)"]),
    (["--set", "n_envs=2", "--set", "n_steps=8", "--set", "batch_size=17"],
     ["batch_size = 17", "at most n_steps x n_envs = 16"]),
    (["--ship", "/proc/xx"], ["--ship /proc/xx/Viscotaxis-v0/seed0.zip", "cannot be"]),
    (["--config", "dup.yml"], ["dup.yml", "the key 'n_envs' is given twice (line 3, column 3)"]),
    (["--config", "tabs.yml"], ["tabs.yml", "found character '\\t' that cannot start any token (line 2, column 1)"]),
])
def test_more_bad_arguments_exit_2_with_one_line(tmp_path, monkeypatch, capsys, restore_signals, argv, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    (tmp_path / "dup.yml").write_text("Viscotaxis-v0:\n  n_envs: 2\n  n_envs: 3\n")
    (tmp_path / "tabs.yml").write_text("Viscotaxis-v0:\n\tn_envs: 2\n")
    assert T.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    for word in words:
        assert word in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "dup.yml", "tabs.yml"]


def _damage(run: Path, case: str) -> None:
    """The damages of a run directory a user may meet (the review's list)."""
    if case == "lock-is-a-directory":
        (run / "train.lock").unlink(missing_ok=True)
        (run / "train.lock").mkdir()
    elif case == "run-json-not-json":
        (run / "run.json").write_text('{"bad')
    elif case == "run-json-not-utf8":
        (run / "run.json").write_bytes(b"\xff\xfe")
    elif case == "run-json-not-a-record":
        (run / "run.json").write_text("[1]")
    elif case == "curve-not-utf8":
        (run / "progress.csv").write_bytes(b"garbage\x00\xff\n1,2\n")
    elif case == "curve-other-columns":
        (run / "progress.csv").write_text("a,b\n1,2\n")
    elif case == "model-json-not-a-record":
        (run / "model.json").write_text("[1]")


@pytest.mark.bad_input(
    "a run directory that cannot be made (`--run-dir /proc/xx`), a `train.lock` that is a directory, a "
    "`run.json` or `model.json` that is not JSON, not UTF-8 or not a run record, a damaged `progress.csv`",
    "resume in `baselines.train`",
    "one line naming the file, exit 2 (`--fresh` to start over); nothing trained",
    section="training")
@pytest.mark.parametrize("case, words", [
    ("proc", ["/proc/xx", "cannot take its training lock"]),
    ("lock-is-a-directory", ["train.lock", "Is a directory"]),
    ("run-json-not-json", ["run.json", "not JSON", "--fresh"]),
    ("run-json-not-utf8", ["run.json", "not UTF-8", "--fresh"]),
    ("run-json-not-a-record", ["run.json", "damaged run record", "--fresh"]),
    ("curve-not-utf8", ["progress.csv", "not UTF-8", "--fresh"]),
    ("curve-other-columns", ["progress.csv", "damaged learning curve", "--fresh"]),
    ("model-json-not-a-record", ["model.json", "damaged run record", "--fresh"]),
])
def test_a_damaged_run_directory_is_one_line_and_exit_2(finished_run, tmp_path, capsys, restore_signals, case, words):
    run = Path("/proc/xx") if case == "proc" else tmp_path / "run"
    if case != "proc":
        shutil.copytree(finished_run, run)
        if case != "model-json-not-a-record":
            _interrupted_copy_in_place(run)
        _damage(run, case)
    argv = ["--env", ENV_ID, "--seed", "3", "--run-dir", str(run), "--no-progress"] + [
        a for item in TINY + [f"n_timesteps={TOTAL}"] for a in ("--set", item)]
    assert T.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    for word in words:
        assert word in err, err


def _interrupted_copy_in_place(run: Path) -> None:
    for name in ("model.zip", "model.json"):
        (run / name).unlink()


def _rewrite_entry(path: Path, name: str, change) -> None:
    """Rewrite the zip entry ``name`` of ``path`` as change(bytes)."""
    tmp = path.with_name("rewrite.zip")
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(tmp, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item.filename, change(data) if item.filename == name else data)
    os.replace(tmp, path)


def _bad_generator(data: bytes) -> bytes:
    state = json.loads(data)
    for key, value in state["env"].items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            value[0]["generator"]["bit_generator"] = "os.system"
            break
    return json.dumps(state).encode()


def _nan_weights(data: bytes) -> bytes:
    weights = torch.load(io.BytesIO(data), weights_only=True)
    name = next(k for k, v in weights.items() if v.is_floating_point())
    weights[name] = weights[name] * float("nan")
    buf = io.BytesIO()
    torch.save(weights, buf)
    return buf.getvalue()


def _wrong_shape_weights(data: bytes) -> bytes:
    weights = torch.load(io.BytesIO(data), weights_only=True)
    name = next(k for k, v in weights.items() if v.is_floating_point() and v.ndim == 2)
    weights[name] = torch.zeros(weights[name].shape[0] + 1, weights[name].shape[1])
    buf = io.BytesIO()
    torch.save(weights, buf)
    return buf.getvalue()


@pytest.mark.bad_input(
    "a shipped-format agent whose `policy.pth` holds NaN weights, or tensors of another shape than its "
    "metadata's network",
    "`SB3Agent.load`, `compare`, `replay`",
    "`ValueError` naming the file and the tensor (it used to act with NaN actions, or print torch's "
    "multi-line size mismatch)",
    section="training")
@pytest.mark.parametrize("change, words", [(_nan_weights, "non-finite weights in"),
                                           (_wrong_shape_weights, "does not fit the network")])
def test_an_agent_with_unusable_weights_is_refused_in_one_line(tmp_path, change, words):
    src = compare.SHIPPED_DIR / "Viscotaxis-v0"
    for suffix in (".zip", ".json"):
        shutil.copy(src / f"seed0{suffix}", tmp_path / f"seed0{suffix}")
    _rewrite_entry(tmp_path / "seed0.zip", "policy.pth", change)
    with pytest.raises(ValueError) as err:
        SB3Agent.load(tmp_path / "seed0.zip")
    assert "\n" not in str(err.value) and words in str(err.value) and "seed0.zip" in str(err.value)


@pytest.mark.bad_input(
    "a newest checkpoint that reads but does not restore (a generator named other than numpy's bit "
    'generators, last observations of another shape, NaN weights)',
    'resume in `baselines.train`',
    'one warning line; resumes from the checkpoint before, bit for bit',
    section='training')
@pytest.mark.parametrize("entry, change, why", [
    ("viscogym/state.json", _bad_generator, "allowed: PCG64"),
    ("policy.pth", _nan_weights, "non-finite weights"),
])
def test_an_inconsistent_newest_checkpoint_falls_back_to_the_one_before(finished_run, tmp_path, capsys, entry, change,
                                                                        why):
    """A newest checkpoint that reads but does not restore (a generator name that is not numpy's, NaN
    weights) is skipped with one warning line; the run resumes from the one before and ends as the
    uninterrupted run does."""
    run = tmp_path / "run"
    _interrupted_copy(finished_run, run)
    _rewrite_entry(run / "checkpoints" / "ckpt_128.zip", entry, change)
    T.train(ENV_ID, 3, _tiny_cfg(), run, progress=False)
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and why in err and "ckpt_128.zip" in err
    assert "resuming from ckpt_96.zip" in out
    assert_same_weights(run / "model.zip", finished_run / "model.zip")


def _state_paths(node, prefix=()):
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    out = []
    for key, value in items:
        out += [prefix + (key,)] + _state_paths(value, prefix + (key,))
    return out


@pytest.mark.bad_input(
    "any node of a newest checkpoint's state set to a hostile value (hypothesis)",
    "resume in `baselines.train`",
    "taken if it fits; otherwise one warning line and a resume from the checkpoint before, bit for bit",
    section="training")
@pytest.mark.slow
def test_any_damage_to_the_newest_checkpoints_state_resumes_or_falls_back(finished_run, tmp_path_factory):
    """Hypothesis sets one node of the newest checkpoint's state.json (any depth) to a hostile value:
    the resume either takes it (the value fitted) or skips it with one warning line and resumes from
    the checkpoint before, ending with the uninterrupted run's weights; never another exception."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    with zipfile.ZipFile(finished_run / "checkpoints" / "ckpt_128.zip") as zf:
        state = json.loads(zf.read("viscogym/state.json"))
    paths = _state_paths(state)
    hostile = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True),
                        st.text(max_size=6), st.lists(st.integers(), max_size=3), st.just({}), st.just([[1.0] * 7] * 99))

    @settings(max_examples=4, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(where=st.sampled_from(paths), value=hostile)
    def resume(where, value):
        run = tmp_path_factory.mktemp("fuzz") / "run"
        _interrupted_copy(finished_run, run)

        def change(data):
            doc = json.loads(data)
            node = doc
            for key in where[:-1]:
                node = node[key]
            node[where[-1]] = value
            return json.dumps(doc).encode()

        _rewrite_entry(run / "checkpoints" / "ckpt_128.zip", "viscogym/state.json", change)
        logged, warned = [], []
        T.train(ENV_ID, 3, _tiny_cfg(), run, progress=False, log=logged.append, warn=warned.append)
        resumed = next(line for line in logged if "resuming from" in line)
        if warned:             # refused: one line, and the run before it resumed to the same end
            assert len(warned) == 1 and "\n" not in warned[0] and "ckpt_128.zip" in warned[0]
            assert "resuming from ckpt_96.zip" in resumed
            assert_same_weights(run / "model.zip", finished_run / "model.zip")
        else:                  # taken as it is
            assert "resuming from ckpt_128.zip" in resumed and (run / "model.zip").exists()
        shutil.rmtree(run.parent)

    resume()


def test_a_landscape_run_resumes_bit_for_bit(tmp_path):
    """ViscotaxisLandscape-v0 gives each swimmer a landscape of its own at its first reset (the field
    bundle's grids grow from one to n_envs): a fresh env restored from a checkpoint takes them, and
    the resumed run ends as the uninterrupted one."""
    env_id = "ViscotaxisLandscape-v0"
    cfg = T.load_config(env_id, overrides=TINY + ["n_timesteps=128"])
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    T.train(env_id, 5, cfg, whole, progress=False, log=lambda *a: None)
    T.train(env_id, 5, T.load_config(env_id, overrides=TINY + ["n_timesteps=96"]), resumed, progress=False,
            log=lambda *a: None)
    (resumed / "model.json").unlink()
    (resumed / "model.zip").unlink()
    said, warned = [], []
    T.train(env_id, 5, cfg, resumed, progress=False, log=said.append, warn=warned.append)
    assert warned == [] and any("resuming from ckpt_96.zip" in line for line in said)
    assert_same_weights(resumed / "model.zip", whole / "model.zip")
    assert _curve(resumed) == _curve(whole)
