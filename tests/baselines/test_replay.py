"""baselines.replay: frames of a policy or a shipped agent written as .gif, .png strip and .mp4
(imageio + imageio-ffmpeg, no moviepy)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from baselines import replay

SHIPPED = Path(replay.__file__).parent / "trained" / "Viscotaxis-v0" / "seed0.zip"


def test_policy_frames_tile_the_episodes_and_end_with_them():
    frames = replay.policy_frames("Viscotaxis-v0", "heuristic", episodes=2, seed=5, beats=6, size=64)
    assert len(frames) == 7 and frames[0].shape == (64, 128, 3)          # start + 6 beats, 2 side by side
    assert not np.array_equal(frames[0], frames[-1])                       # it moved


def test_agent_replay_writes_gif_strip_and_mp4(tmp_path):
    frames = replay.agent_frames("Viscotaxis-v0", SHIPPED, episodes=1, seed=7, beats=8, size=64)
    assert len(frames) == 9 and frames[0].shape == (64, 64, 3)
    gif = replay.write(frames, tmp_path / "a.gif", fps=10)
    with Image.open(gif) as im:
        assert im.n_frames == 9 and im.size == (64, 64)
    png = replay.write(frames, tmp_path / "a.png", fps=10, strip=3)
    with Image.open(png) as im:
        assert im.size == (3 * 64 + 2 * 4, 64)
    mp4 = replay.write(frames, tmp_path / "a.mp4", fps=10)
    assert mp4.stat().st_size > 1000 and not list(tmp_path.glob("*.part*"))
    import imageio.v2 as imageio

    with imageio.get_reader(str(mp4), format="FFMPEG") as reader:     # H.264, yuv420p, 10 fps, 9 frames
        meta, back = reader.get_meta_data(), [f for f in reader]
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p") and meta["fps"] == 10
    assert len(back) == 9 and back[0].shape == (64, 64, 3) and back[0].dtype == np.uint8
    err = [np.abs(b.astype(int) - f.astype(int)).mean() for b, f in zip(back, frames)]
    assert max(err) < 6, err            # lossy (about 3 grey levels off at 64 px; frame 0 and 8 differ by ~35)


BASE = ["--env", "Viscotaxis-v0", "--policy", "passive", "--beats", "2", "--size", "64"]


@pytest.mark.bad_input(
    '`replay --fps 0` (or negative), `--strip` for a `.gif`, an output name of over 255 bytes, a hand-made '
    'policy on an env whose observation it cannot read (`--policy klinotaxis --env Viscotaxis-v0`)',
    '`python -m baselines.replay`',
    'one line naming the option, exit 2, before anything is rendered (a ZeroDivisionError, an IndexError '
    'traceback, an ignored option before)',
    section='commands')
@pytest.mark.parametrize("argv, message", [
    (["--env", "Viscotaxis-v0", "--policy", "passive", "--out", "x.avi"], "expected a .mp4, .gif or .png"),
    (["--env", "Viscotaxis-v0", "--out", "x.gif"], "one of the arguments"),
    ([*BASE, "--fps", "0", "--out", "x.gif"], "--fps 0: expected a whole number from 1 to 120"),
    ([*BASE, "--fps", "-5", "--out", "x.mp4"], "--fps -5: expected a whole number from 1 to 120"),
    ([*BASE, "--strip", "5", "--out", "x.gif"], "--strip 5: only for a .png strip, not a .gif"),
])
def test_bad_arguments_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as err:
        replay.main(argv)
    err_text = capsys.readouterr().err
    assert err.value.code == 2 and message in err_text and err_text.count("\n") == 1


def test_a_policy_that_cannot_read_the_env_and_a_long_name_are_one_line(tmp_path, capsys):
    status = replay.main(["--env", "Viscotaxis-v0", "--policy", "klinotaxis", "--beats", "2", "--size", "64",
                          "--out", str(tmp_path / "k.gif")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1
    assert "policy klinotaxis: reads the egocentric observation; Viscotaxis-v0 gives the compass one" in err
    from baselines.evaluation import rollout
    from baselines.policies import make

    with pytest.raises(ValueError, match="policy klinotaxis: reads the egocentric observation"):
        rollout(make("klinotaxis"), "Viscotaxis-v0", episodes=1, beats=1)      # compare and score too
    status = replay.main([*BASE, "--out", str(tmp_path / ("a" * 252 + ".gif"))])
    err = capsys.readouterr().err
    assert status == 2 and "a file name of 256 bytes; allowed: at most 255" in err
    assert replay.main([*BASE, "--out", str(tmp_path / ("a" * 245 + ".gif"))]) == 0     # a legal long name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a" * 245 + ".gif"]


@pytest.mark.bad_input(
    'Ctrl-C or SIGTERM while a `.mp4` is written',
    '`python -m baselines.replay`',
    'one line `interrupted`, exit 130; the encoder stopped and no partial file left',
    section='commands')
def test_an_interrupted_video_leaves_no_partial_file(tmp_path):
    def frames():
        for k in range(4):
            yield np.full((32, 32, 3), 40 * k, dtype=np.uint8)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        replay.write(frames(), tmp_path / "v.mp4", fps=5)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.bad_input(
    '`replay --size 2048 --episodes 8` to a `.gif` (18.8 GiB of frames)',
    '`python -m baselines.replay`',
    'one line with the estimate, exit 2; a `.mp4` is streamed to its encoder, never held',
    section='files',
    also=('tests/baselines/test_replay.py::test_a_video_is_streamed_to_its_encoder',))
def test_frames_that_would_not_fit_in_memory_are_refused_before_rendering(capsys):
    """8 swimmers at 2048 px for 201 frames would hold 18.8 GiB as a .gif: one line, exit 2, at once."""
    with pytest.raises(SystemExit) as err:
        replay.main(["--env", "Viscotaxis-v0", "--policy", "passive", "--size", "2048", "--episodes", "8",
                     "--out", "x.gif"])
    out = capsys.readouterr().err
    assert err.value.code == 2 and out.count("\n") == 1 and "18.8 GiB" in out and "a .mp4 is streamed" in out


def test_a_video_is_streamed_to_its_encoder(tmp_path):
    """write() takes frames one at a time for a .mp4: a generator is consumed, never listed."""
    seen = []

    def frames():
        for k in range(5):
            seen.append(k)
            yield np.full((32, 32, 3), 40 * k, dtype=np.uint8)

    mp4 = replay.write(frames(), tmp_path / "s.mp4", fps=5)
    assert seen == [0, 1, 2, 3, 4] and mp4.stat().st_size > 500
