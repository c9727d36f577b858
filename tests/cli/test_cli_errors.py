"""Arguments a user gets wrong are one line on stderr and exit status 2, before any work."""
import pytest

from viscogym import cli


@pytest.mark.bad_input(
    '`passive --angles 100000000`, `bench env --episodes 10`, `bench env --env Nope-v0`',
    '`viscogym`',
    'one line, exit 2',
    section='commands')
@pytest.mark.parametrize("argv, words", [
    (["passive", "--angles", "100000000"], "--angles = 100000000: allowed 1 to 4096"),
    (["bench", "env", "--episodes", "10", "--beats", "2"], "--episodes 10: expected a multiple of 64"),
    (["bench", "env", "--env", "Nope-v0", "--quick"], "--env Nope-v0: not a viscogym environment"),
    (["bench", "env", "--beads", "1", "--quick"], "--beads 1: expected a whole number from 3"),
    (["calibrate", "viscotaxis", "--out", "/proc/t.json"], "its folder /proc cannot be written"),
])
def test_a_bad_argument_is_one_line_and_exit_2(argv, words, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
