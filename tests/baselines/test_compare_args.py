"""python -m baselines.compare refuses bad arguments in one line, exit status 2, before any work."""
import pytest

from baselines import compare


@pytest.mark.bad_input(
    '`--episodes 0`, `--beats -5`, `--runs` of a missing folder, `--out /dev/full`, a `--reference` '
    'that is a device, not UTF-8 or not a table, `--train-seeds -1`, `--train-seeds` without `--budget`',
    '`python -m baselines.compare`',
    'one line, exit 2, before any work',
    section='commands')
@pytest.mark.parametrize("argv, words", [
    (["--episodes", "0"], "--episodes 0: expected a whole number from 1"),
    (["--beats", "-5"], "--beats -5: expected a whole number from 1"),
    (["--seed", "-1"], "--seed -1"),
    (["--runs", "no/such/folder"], "--runs no/such/folder: no such folder"),
    (["--out", "/dev/full"], "--out /dev/full: is a file"),
    (["--reference", "/dev/zero"], "is a character device"),
    (["--reference", "bad.csv"], "not UTF-8 text"),
    (["--reference", "other.csv"], "not a comparison table"),
    (["--budget", "--train-seeds", "-1"], "--train-seeds -1: expected whole numbers from 0 to 4294967295"),
    (["--train-seeds", "5"], "--train-seeds: only with --budget"),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.csv").write_bytes(b"env_id,policy\n\xff\n")
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(SystemExit) as err:
        compare.main(argv)
    out = capsys.readouterr().err
    assert err.value.code == 2 and out.count("\n") == 1 and words in out
    assert not (tmp_path / "out").exists()


def test_a_task_given_twice_is_compared_once(monkeypatch, tmp_path):
    seen = {}
    monkeypatch.setattr(compare, "run", lambda kind, envs, *a, **k: seen.setdefault("envs", envs) and 0)
    compare.main(["--env", "Viscotaxis-v0", "--env", "ViscotaxisNoisy-v0", "--env", "Viscotaxis-v0",
                  "--out", str(tmp_path / "o")])
    assert seen["envs"] == ["Viscotaxis-v0", "ViscotaxisNoisy-v0"]
