"""Arguments a user gets wrong are one line on stderr and exit status 2, before any work."""
import pytest

from viscogym import cli


@pytest.mark.bad_input(
    '`passive --angles 100000000`, `passive --beats 100000000`, `bench env --episodes 10`, `bench env --env Nope-v0`, '
    'an option of another bench target (`bench tolerance --episodes 64`, `bench spp --beads 30`), '
    '`bench tolerance --plot x.txt`',
    '`viscogym`',
    'one line, exit 2',
    section='commands')
@pytest.mark.parametrize("argv, words", [
    (["passive", "--angles", "100000000"], "--angles = 100000000: allowed 1 to 4096"),
    (["bench", "env", "--episodes", "10", "--beats", "2"], "--episodes 10: expected a multiple of 64"),
    (["bench", "env", "--env", "Nope-v0", "--quick"], "--env Nope-v0: not a viscogym environment"),
    (["bench", "env", "--beads", "1", "--quick"], "--beads 1: expected a whole number from 3"),
    (["calibrate", "viscotaxis", "--out", "/proc/t.json"], "its folder /proc cannot be written"),
    (["bench", "tolerance", "--episodes", "64", "--quick"], "--episodes: an option of `viscogym bench env`, not of bench tolerance"),
    (["bench", "spp", "--beads", "30"], "--beads: an option of `viscogym bench env / peer`, not of bench spp"),
    (["bench", "--plot", "x.png", "--quick"], "--plot: an option of `viscogym bench tolerance`, not of bench physics"),
    (["bench", "env", "--accuracy", "--quick"], "--accuracy: an option of `viscogym bench spp`, not of bench env"),
    (["bench", "tolerance", "--plot", "tol.txt", "--quick"], "--plot tol.txt: expected a figure file ending in"),
    (["passive", "--beats", "100000000", "--angles", "2"], "--beats = 100000000: allowed 2 to 1000000"),
])
def test_a_bad_argument_is_one_line_and_exit_2(argv, words, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


@pytest.mark.bad_input(
    'an option argparse cannot read (`passive --angles 2.5`, `passive --alphas` without values, '
    '`measure viscotaxis --bogus`, an unknown command `nope`, a missing scene or `--out`, `bench nope`)',
    '`viscogym`',
    'one line `viscogym COMMAND: error: ...`, exit 2 (no usage block)',
    section='commands')
@pytest.mark.parametrize("argv, words", [
    (["passive", "--angles", "2.5"], "viscogym passive: error: argument --angles: invalid int value: '2.5'"),
    (["passive", "--alphas"], "viscogym passive: error: argument --alphas: expected at least one argument"),
    (["measure", "viscotaxis", "--bogus"], "viscogym: error: unrecognized arguments: --bogus"),
    (["nope"], "viscogym: error: argument COMMAND: invalid choice: 'nope'"),
    (["measure"], "viscogym measure: error: the following arguments are required: scene"),
    (["calibrate", "viscotaxis"], "viscogym calibrate: error: the following arguments are required: --out"),
    (["bench", "nope"], "viscogym bench: error: argument target: invalid choice: 'nope'"),
])
def test_an_argument_argparse_cannot_read_is_one_line_without_the_usage(argv, words, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and err.startswith(words), err
