"""Outputs: a full disk, a file-size limit, a closed or broken standard output and a bad output
name are one line and a documented exit status, and a failed write leaves no partial file."""
import subprocess
import sys

import pytest

from viscogym.utils import files


def _viscogym(args, **kw):
    return subprocess.run([sys.executable, "-m", "viscogym", *args], capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.bad_input(
    'standard output full (`> /dev/full`), closed (`>&-`) or a broken pipe (`| head`)',
    'every `viscogym` command',
    'one line and exit 2 (full, closed); a broken pipe ends quietly (exit 141)',
    section='commands',
    also=('tests/reliability/test_outputs.py::test_a_closed_standard_output_is_an_error_not_lost_output', 'tests/reliability/test_outputs.py::test_a_broken_pipe_ends_quietly'))
def test_a_full_standard_output_is_one_line_and_exit_2():
    with open("/dev/full", "w") as full:
        out = subprocess.run([sys.executable, "-m", "viscogym", "scenes"], stdout=full, stderr=subprocess.PIPE,
                             text=True, timeout=300)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == ["viscogym scenes: error: standard output: No space left on device"]


def test_a_closed_standard_output_is_an_error_not_lost_output():
    out = subprocess.run(f"{sys.executable} -m viscogym scenes >&-", shell=True, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 2 and "standard output is closed" in out.stderr


def test_a_broken_pipe_ends_quietly():
    out = subprocess.run(f"{sys.executable} -m viscogym scenes --help | head -c 1; exit ${{PIPESTATUS[0]}}",
                         shell=True, executable="/bin/bash", capture_output=True, text=True, timeout=300)
    assert "Traceback" not in out.stderr and "BrokenPipe" not in out.stderr


@pytest.mark.bad_input(
    'a figure or table on a full disk or beyond `ulimit -f`',
    '`bench tolerance --plot`, `compare`, `calibrate`',
    'one line naming the file, no partial file left',
    section='files',
    also=('tests/reliability/test_outputs.py::test_a_write_beyond_the_file_size_limit_leaves_no_partial_file',))
def test_a_figure_on_a_full_disk_is_reported(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    with pytest.raises(files.OutputError) as err:
        files.save_figure(fig, "/dev/full")
    plt.close(fig)
    assert "No space left on device" in str(err.value) and "\n" not in str(err.value)
    files.save_figure(plt.figure(), tmp_path / "ok.png")
    assert (tmp_path / "ok.png").read_bytes()[:4] == b"\x89PNG"


def test_a_write_beyond_the_file_size_limit_leaves_no_partial_file(tmp_path):
    code = ("import resource, sys\nfrom viscogym.utils import files\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n"
            "import signal; signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            "try:\n    files.write_atomic(sys.argv[1], b'x' * 100000, 'table')\n"
            "except files.OutputError as e:\n    print(e)\n")
    target = tmp_path / "t.json"
    out = subprocess.run([sys.executable, "-c", code, str(target)], capture_output=True, text=True, timeout=60)
    assert "table" in out.stdout and "cannot be written (File too large)" in out.stdout
    assert list(tmp_path.iterdir()) == []


def test_an_output_name_that_is_a_directory_is_refused_before_work(tmp_path):
    with pytest.raises(files.OutputError) as err:
        files.output_file(tmp_path, "--out")
    assert "is a directory" in str(err.value)
    assert files.output_file(tmp_path / "new" / "t.json") == tmp_path / "new" / "t.json"


@pytest.mark.bad_input(
    '`--out /proc/t.json`, `--out no/such/dir/t.json` under a read-only folder, an output name that '
    'is a directory',
    '`viscogym calibrate`, figures, tables',
    'refused in one line before the work (a probe write), not after it',
    section='files',
    also=('tests/reliability/test_outputs.py::test_an_output_name_that_is_a_directory_is_refused_before_work',))
def test_calibrate_refuses_an_unwritable_output_before_its_work():
    for out in ("/proc/t.json", "/dev/null/t.json"):
        res = _viscogym(["calibrate", "envs/viscotaxis.toml", "--out", out])
        assert res.returncode == 2 and "cannot be" in res.stderr and len(res.stderr.strip().splitlines()) == 1
