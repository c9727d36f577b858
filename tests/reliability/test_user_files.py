"""The one reader of user files (viscogym/utils/files.py) and the readers built on it: a FIFO, a device,
an oversized, non-UTF-8, too deeply nested or truncated file is one line naming the file, never a hang,
an unbounded read or a traceback."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from viscogym.simulation import load_scene
from viscogym.simulation.scene import SceneError
from viscogym.utils import files


def _one_line(err) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


def test_a_fifo_is_refused_at_once_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "table.json"
    os.mkfifo(fifo)
    code = ("import sys; from viscogym.utils import files\n"
            "try:\n    files.read_json(sys.argv[1], 'model.rates =')\nexcept files.UserFileError as e:\n    print(e)")
    out = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=60)
    assert "is a FIFO; allowed: a regular file" in out.stdout


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a character device"), ("/", "a directory")])
def test_devices_and_directories_are_refused_before_reading(path, kind):
    with pytest.raises(files.UserFileError) as err:
        files.read_bytes(path, "field.grid_file =")
    assert f"is {kind}" in _one_line(err)


def test_a_file_larger_than_the_limit_is_refused_and_at_most_the_limit_is_read(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 5000)
    assert files.read_bytes(big, "scene", limit=5000) == b"#" * 5000
    with pytest.raises(files.UserFileError) as err:
        files.read_bytes(big, "scene", limit=4999)
    assert "larger than 4,999 bytes" in _one_line(err)


def test_text_json_and_arrays_fail_in_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{"a": "\xff"}')
    with pytest.raises(files.UserFileError) as err:
        files.read_json(bad, "agent metadata")
    assert "not UTF-8 text (byte 7)" in _one_line(err)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(files.UserFileError) as err:
        files.read_json(deep, "agent metadata")
    assert "nested too deeply" in _one_line(err)
    digits = tmp_path / "digits.json"
    digits.write_text('{"count": ' + "9" * 5000 + "}")
    with pytest.raises(files.UserFileError) as err:
        files.read_json(digits, "model.rates =")
    assert "digits" in _one_line(err)
    empty = tmp_path / "empty.npy"
    empty.write_bytes(b"")
    with pytest.raises(files.UserFileError) as err:
        files.read_npy(empty, "field.grid_file =")
    assert "not a .npy array" in _one_line(err)
    objects = tmp_path / "objects.npy"
    np.save(objects, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(files.UserFileError) as err:
        files.read_npy(objects, "field.grid_file =")
    assert "not a .npy array" in _one_line(err)


def _scene(tmp_path, body: str):
    path = tmp_path / "scene.toml"
    path.write_text(body)
    return path


@pytest.mark.bad_input(
    'a FIFO, `/dev/zero`, a directory, an oversized, non-UTF-8, too deeply nested (`[` x 100000) or '
    '5000-digit file',
    "`model.rates`, `field.grid_file`, a scene, a hyperparameter file, a sweep's results file",
    'one line naming the key or file and what is allowed',
    section='files',
    also=('tests/reliability/test_user_files.py::test_a_fifo_is_refused_at_once_without_waiting_for_a_writer', 'tests/reliability/test_user_files.py::test_devices_and_directories_are_refused_before_reading', 'tests/reliability/test_user_files.py::test_a_file_larger_than_the_limit_is_refused_and_at_most_the_limit_is_read', 'tests/reliability/test_user_files.py::test_text_json_and_arrays_fail_in_one_line', 'tests/reliability/test_user_files.py::test_a_results_file_that_is_a_device_is_refused_not_read'))
def test_the_scene_and_model_readers_report_a_fifo_a_device_and_a_deep_file_as_scene_errors(tmp_path):
    from viscogym.simulation.landscapes import read_grid_file
    from viscogym.simulation.rates import read_table

    fifo = tmp_path / "rates.json"
    os.mkfifo(fifo)
    with pytest.raises(SceneError) as err:
        read_table(fifo)
    assert "model.rates =" in _one_line(err) and "is a FIFO" in _one_line(err)
    with pytest.raises(SceneError) as err:
        read_grid_file("/dev/zero")
    assert "field.grid_file =" in _one_line(err) and "is a character device" in _one_line(err)
    with pytest.raises(SceneError) as err:
        load_scene(_scene(tmp_path, "a = " + "[" * 50_000 + "]" * 50_000 + "\n"))
    assert "nested too deeply" in _one_line(err) or "not valid TOML" in _one_line(err)
    with pytest.raises(SceneError) as err:
        load_scene(_scene(tmp_path, "[flagellum]\nbeads = " + "1" * 5000 + "\n"))
    assert "digits" in _one_line(err) or "not valid TOML" in _one_line(err)
    with pytest.raises(SceneError) as err:
        load_scene(fifo)
    assert "not a regular file" in _one_line(err) or "is a FIFO" in _one_line(err)


@pytest.mark.bad_input(
    'an agent\'s `seed<k>.json` with `net_arch: [100000, 100000]` (40 GB), `frame_stack: "8"`, '
    '`n_envs: 21.7`, an unknown algorithm or `env_id: "evilmod:Viscotaxis-v0"`, `eta_rate: NaN`, a network or '
    'frame stack its weights do not fit, or JSON that is not an object (`[]`, `null`, `0`)',
    '`SB3Agent.load`, `replay`, `compare`, `score`',
    '`ValueError` naming the file and the key, before a model is built or anything imported',
    section='files')
@pytest.mark.parametrize("change, words", [
    (lambda m: m["config"]["policy_kwargs"].update(net_arch=[100000, 100000]), "net_arch"),
    (lambda m: m["config"].update(frame_stack="8"), "config.frame_stack"),
    (lambda m: m["config"].update(n_envs=21.7), "config.n_envs"),
    (lambda m: m["config"].update(algo="evil"), "config.algo"),
    (lambda m: m.update(env_id="evilmod:Viscotaxis-v0"), "is not a viscogym environment id"),
    (lambda m: m.update(config=None), "config"),
    (lambda m: m["config"].update(eta_rate=float("nan")), "config.eta_rate"),
    (lambda m: m["config"]["policy_kwargs"].update(net_arch=[32, 32]), "does not fit the network"),
    (lambda m: m["config"].update(frame_stack=4), "does not fit the network"),
    (lambda m: m.clear() or m.update(x=[]), "env_id"),
])
def test_agent_metadata_is_checked_before_a_model_is_built(tmp_path, change, words):
    """A seed<k>.json whose network would take 40 GB, whose types are coerced or whose env id names a
    module: one line naming the key, before any allocation or import."""
    import json
    import shutil

    pytest.importorskip("stable_baselines3")
    from baselines.compare import SHIPPED_DIR
    from baselines.policies import SB3Agent

    src = SHIPPED_DIR / "Viscotaxis-v0" / "seed0"
    shutil.copyfile(src.with_suffix(".zip"), tmp_path / "seed0.zip")
    meta = json.loads(src.with_suffix(".json").read_text())
    change(meta)
    (tmp_path / "seed0.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError) as err:
        SB3Agent.load(tmp_path / "seed0.zip")
    assert words in _one_line(err) and "seed0.json" in _one_line(err)


def test_a_results_file_that_is_a_device_is_refused_not_read(tmp_path):
    from viscogym.reproduce.sweep import ResultsFile, SweepConfigError

    link = tmp_path / "sweep.jsonl"
    link.symlink_to("/dev/zero")
    with pytest.raises(SweepConfigError) as err:
        ResultsFile(link, "m:f").load()
    assert "is a symbolic link" in _one_line(err)          # refused before its target is even looked at
    deep = tmp_path / "deep.jsonl"
    deep.write_text("[" * 100_000 + "\n")
    with pytest.warns(RuntimeWarning, match="1 unreadable line"):
        assert ResultsFile(deep, "m:f").load() == {}


@pytest.mark.bad_input(
    '1000 landscape envs with `field.nodes = 2048` (31.2 GiB of grids)',
    '`gym.make_vec`, the engine',
    '`SceneError` with the estimate and the 4 GiB limit, before allocating',
    section='files')
def test_landscape_grids_beyond_the_memory_limit_are_refused_before_allocation():
    import gymnasium as gym

    import viscogym  # noqa: F401

    env = gym.make_vec("ViscotaxisLandscape-v0", num_envs=1000, overrides={"field.nodes": 2048})
    with pytest.raises(SceneError) as err:
        env.reset(seed=0)
    assert "31.2 GiB" in _one_line(err) and "field.nodes = 2048" in _one_line(err)


@pytest.mark.bad_input(
    "a model zip or a newest checkpoint that is a FIFO; a `policy.pth` that unpacks to 1.5 GiB (a "
    "1.6 MB zip of zeros)",
    "`SB3Agent.load`, `baselines.score`, `replay`, resume in `baselines.train`",
    "one line naming the file before anything is read or unpacked (a FIFO used to hang, the bomb to take "
    "4.6 GB); on resume the damaged-checkpoint warning",
    section="files")
def test_a_fifo_zip_and_a_decompression_bomb_are_refused_before_reading(tmp_path):
    import io
    import os
    import zipfile

    pytest.importorskip("stable_baselines3")
    from baselines.checkpoint import TENSOR_LIMIT, read_tensors
    from baselines.score import load_sb3_ppo

    fifo = tmp_path / "agent.zip"
    os.mkfifo(fifo)
    with pytest.raises(ValueError) as err:       # UserFileError is a ValueError
        read_tensors(fifo)
    assert "is a FIFO" in _one_line(err)
    with pytest.raises(ValueError, match="is a FIFO"):
        load_sb3_ppo(fifo, 3)
    bomb = tmp_path / "bomb.zip"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as zf, zf.open("policy.pth", "w", force_zip64=True) as fh:
        block = bytes(1 << 24)
        for _ in range(TENSOR_LIMIT // len(block) + 1):
            fh.write(block)
    assert bomb.stat().st_size < 4 << 20
    with pytest.raises(ValueError) as err:
        read_tensors(bomb)
    assert "policy.pth unpacks to" in _one_line(err) and "allowed: at most" in str(err.value)
    with pytest.raises(ValueError, match="policy.pth unpacks to"):
        load_sb3_ppo(bomb, 3)


@pytest.mark.bad_input(
    "`baselines.score`, `cards`, `replay`, `compare`, `constant` with standard output closed (`>&-`) or "
    "full (`> /dev/full`); `cards --results` a FIFO or `/dev/zero`, `--trained` a missing folder",
    "the baselines' commands",
    "one line and exit 2 (a closed stdout used to lose the scores with exit 0; the FIFO to hang)",
    section="commands")
def test_the_baselines_commands_report_a_closed_or_full_stdout_and_bad_cards_inputs(tmp_path):
    import os
    import subprocess
    import sys

    agent = ["--agent", "baselines/trained/Viscotaxis-v0/seed0.zip", "--env", "Viscotaxis-v0", "--episodes", "2",
             "--beats", "3"]
    root = Path(__file__).resolve().parents[2]
    closed = subprocess.run([sys.executable, "-m", "baselines.score", *agent], cwd=root, stdout=None, stdin=None,
                            stderr=subprocess.PIPE, text=True, timeout=300, close_fds=True,
                            preexec_fn=lambda: os.close(1))
    assert closed.returncode == 2 and closed.stderr.strip() == "python -m baselines.score: error: standard output is closed"
    with open("/dev/full", "w") as full:
        res = subprocess.run([sys.executable, "-m", "baselines.score", *agent], cwd=root, stdout=full,
                             stderr=subprocess.PIPE, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "No space left" in res.stderr
    with open("/dev/full", "w") as full:            # compare's own handler names standard output too
        res = subprocess.run([sys.executable, "-m", "baselines.compare", "--env", "Viscotaxis-v0", "--episodes", "1",
                              "--beats", "1", "--out", str(tmp_path / "cmp"), "--no-progress"], cwd=root, stdout=full,
                             stderr=subprocess.PIPE, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [
        "python -m baselines.compare: error: standard output: No space left on device"], res.stderr
    fifo = tmp_path / "r.csv"
    os.mkfifo(fifo)
    for args, words in ((["--results", str(fifo)], "is a FIFO"), (["--results", "/dev/zero"], "character device"),
                        (["--trained", str(tmp_path / "nope")], "no such folder")):
        res = subprocess.run([sys.executable, "-m", "baselines.cards", *args], cwd=root, capture_output=True,
                             text=True, timeout=60)
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and words in res.stderr


@pytest.mark.parametrize("document", ["[]", "null", "0"])
def test_agent_metadata_that_is_not_an_object_is_one_line(tmp_path, document):
    import shutil

    pytest.importorskip("stable_baselines3")
    from baselines.compare import SHIPPED_DIR
    from baselines.policies import SB3Agent

    shutil.copyfile(SHIPPED_DIR / "Viscotaxis-v0" / "seed0.zip", tmp_path / "seed0.zip")
    (tmp_path / "seed0.json").write_text(document)
    with pytest.raises(ValueError) as err:
        SB3Agent.load(tmp_path / "seed0.zip")
    assert "seed0.json: expected a JSON object of training metadata" in _one_line(err)


def _zip_with(path, entries: dict) -> None:
    import zipfile

    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries.items():
            zf.writestr(name, data)


@pytest.mark.bad_input(
    "a damaged agent zip: no `policy.pth`, a `policy.pth` of text or of a saved list, an extra tensor, "
    "NaN weights, a file that is not a zip",
    "`SB3Agent.load`, `replay`, `compare`, `score`",
    "`ValueError` in one line naming the zip and what is wrong (tracebacks of KeyError, BadZipFile, "
    "RuntimeError before)",
    section="files")
def test_a_damaged_agent_zip_is_one_line_wherever_it_is_loaded(tmp_path):
    import io
    import zipfile

    torch = pytest.importorskip("torch")
    from baselines.checkpoint import read_tensors
    from baselines.compare import SHIPPED_DIR
    from baselines.policies import SB3Agent
    from baselines.score import load_sb3_ppo

    src = SHIPPED_DIR / "Viscotaxis-v0" / "seed0"
    meta = src.with_suffix(".json").read_text()
    with zipfile.ZipFile(src.with_suffix(".zip")) as zf:
        good = read_tensors(src.with_suffix(".zip"))["policy"]
        others = {n: zf.read(n) for n in zf.namelist() if n != "policy.pth"}

    def saved(value) -> bytes:
        buf = io.BytesIO()
        torch.save(value, buf)
        return buf.getvalue()

    cases = {
        "nopolicy": ({**others}, "not a stable-baselines3 zip with a policy.pth"),
        "text": ({**others, "policy.pth": b"hello"}, "policy.pth is not a file of weights"),
        "list": ({**others, "policy.pth": saved([1, 2, 3])}, "policy.pth holds a list; expected a state dict"),
        "extra": ({**others, "policy.pth": saved({**good, "extra.weight": torch.zeros(2)})}, "does not fit"),
        "nan": ({**others, "policy.pth": saved({k: v * float("nan") for k, v in good.items()})},
                "non-finite weights in"),
    }
    for name, (entries, words) in cases.items():
        path = tmp_path / f"{name}.zip"
        _zip_with(path, entries)
        (tmp_path / f"{name}.json").write_text(meta)
        with pytest.raises(ValueError) as err:
            SB3Agent.load(path)
        assert words in _one_line(err) and f"{name}.zip" in _one_line(err), _one_line(err)
        if name != "extra":            # the weights-only reader of score checks what it reads the same way
            with pytest.raises(ValueError) as err:
                load_sb3_ppo(path, 3)
            assert "--agent" in _one_line(err) and f"{name}.zip" in _one_line(err), _one_line(err)
    (tmp_path / "notzip.zip").write_bytes(b"PK not really")
    (tmp_path / "notzip.json").write_text(meta)
    with pytest.raises(ValueError) as err:
        SB3Agent.load(tmp_path / "notzip.zip")
    assert "not a zip file" in _one_line(err)


def test_an_agent_is_evaluated_on_the_task_not_on_its_metadata_env_kwargs(tmp_path):
    """A seed<k>.json whose config asks for another gradient and C0 range: the agent's rows are still
    those of the task itself (the same returns as the untouched agent)."""
    import json
    import shutil

    pytest.importorskip("stable_baselines3")
    from baselines.compare import SHIPPED_DIR
    from baselines.evaluation import rollout
    from baselines.policies import SB3Agent

    src = SHIPPED_DIR / "Viscotaxis-v0" / "seed0"
    shutil.copyfile(src.with_suffix(".zip"), tmp_path / "seed0.zip")
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["config"]["env_kwargs"] = {"alpha": 4.0, "c0_max": 5.0}
    (tmp_path / "seed0.json").write_text(json.dumps(meta))
    changed = rollout(SB3Agent.load(tmp_path / "seed0.zip"), "Viscotaxis-v0", episodes=2, beats=3).returns()
    plain = rollout(SB3Agent.load(src.with_suffix(".zip")), "Viscotaxis-v0", episodes=2, beats=3).returns()
    assert np.array_equal(changed, plain)
