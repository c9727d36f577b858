"""Rendering: rgb_array frames, videos, and what the frames show."""
import itertools
import sys
import types
import warnings
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np

from tests.envs.common import actions, viscotaxis_log_eta


def test_render_frame():
    env = gym.make("Viscotaxis-v0", render_mode="rgb_array", max_beats=5)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (400, 400, 3)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10     # field, contours, trail, flagellum
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (400, 400, 3)


def _episode_frames(max_beats=5):
    """The rgb_array frames of one seeded episode (the reset frame and one per beat) and its env."""
    env = gym.make("Viscotaxis-v0", render_mode="rgb_array", max_beats=max_beats)
    env.reset(seed=0)
    frames, done = [env.render()], False
    while not done:
        *_, te, tr, _ = env.step(np.array([0.5], np.float32))
        frames.append(env.render())
        done = te or tr
    env.close()
    return env, frames


def _read_mp4(path):
    """The frames and metadata of an .mp4, decoded by imageio's ffmpeg plugin."""
    import imageio.v2 as imageio

    with imageio.get_reader(str(path), format="FFMPEG") as reader:
        return [f for f in reader], reader.get_meta_data()


def _assert_video_of(path, frames, fps):
    """``path`` is an H.264 / yuv420p mp4 at ``fps`` holding ``frames`` in order (lossy: each decoded
    frame is within 3 grey levels on average of its own frame, and nearer to it than to any other)."""
    assert path.stat().st_size > 1000
    got, meta = _read_mp4(path)
    assert len(got) == len(frames) and got[0].shape == frames[0].shape and got[0].dtype == np.uint8
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p") and meta["fps"] == fps
    err = np.array([[np.abs(g.astype(int) - f.astype(int)).mean() for f in frames] for g in got])
    assert np.all(np.diag(err) < 3.0), np.diag(err)
    assert np.array_equal(err.argmin(axis=1), np.arange(len(frames))), err


def test_episode_recorded_to_mp4_without_moviepy(tmp_path):
    """The project's own recorder (baselines.replay.write: imageio + imageio-ffmpeg) writes an
    episode's frames at the env's render_fps; read back: the reset frame + 5 beats, 400 x 400."""
    from baselines import replay

    env, frames = _episode_frames()
    assert len(frames) == 6
    fps = env.metadata["render_fps"]
    out = replay.write(frames, tmp_path / "episode.mp4", fps=fps)
    _assert_video_of(out, frames, fps)


class _ClipStandIn:
    """moviepy's ``ImageSequenceClip(frames, fps=...)`` as gymnasium's RecordVideo calls it:
    records what it is given and writes the mp4 through baselines.replay.write."""

    clips: ClassVar[list] = []

    def __init__(self, frames, fps):
        self.frames, self.fps, self.written = list(frames), fps, []
        _ClipStandIn.clips.append(self)

    def write_videofile(self, path, logger=None):
        from baselines import replay

        self.written.append((path, logger))
        replay.write(self.frames, Path(path), fps=self.fps)


def test_record_video_wrapper_gets_the_episode_frames_at_render_fps(tmp_path, monkeypatch):
    """Gymnasium's RecordVideo on the env, with moviepy (which it imports in ``__init__`` as
    ``import moviepy`` and in ``stop_recording`` as ``from moviepy.video.io.ImageSequenceClip import
    ImageSequenceClip``) replaced by a stand-in: one clip per episode with the reset frame + one
    per beat, the very frames ``env.render()`` gives, uint8 400 x 400 x 3, at metadata["render_fps"],
    written to ``<folder>/rl-video-episode-0.mp4`` with moviepy's logger off."""
    from gymnasium.wrappers import RecordVideo

    names = ["moviepy", "moviepy.video", "moviepy.video.io", "moviepy.video.io.ImageSequenceClip"]
    modules = [types.ModuleType(n) for n in names]
    for parent, child, name in zip(modules, modules[1:], names[1:]):
        setattr(parent, name.rsplit(".", 1)[1], child)
    modules[-1].ImageSequenceClip = _ClipStandIn
    for name, module in zip(names, modules):
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr(_ClipStandIn, "clips", [])

    _, expected = _episode_frames()
    env = gym.make("Viscotaxis-v0", render_mode="rgb_array", max_beats=5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
        rec.reset(seed=0)
        done = False
        while not done:
            *_, te, tr, _ = rec.step(np.array([0.5], np.float32))
            done = te or tr
        rec.close()
    assert len(_ClipStandIn.clips) == 1
    clip = _ClipStandIn.clips[0]
    assert clip.fps == env.metadata["render_fps"] == 10
    assert len(clip.frames) == 6                                        # the reset frame + 5 beats
    assert all(f.dtype == np.uint8 and f.shape == (400, 400, 3) for f in clip.frames)
    assert all(np.array_equal(f, e) for f, e in zip(clip.frames, expected))
    path = tmp_path / "videos" / "rl-video-episode-0.mp4"
    assert clip.written == [(str(path), None)]
    assert list((tmp_path / "videos").iterdir()) == [path]
    _assert_video_of(path, expected, 10)


# ------------------------------------------------------------------------------ frame content
SIZE, VIEW = 400, 4.0            # pixels, and the documented view width in L
SCALE = SIZE / VIEW              # pixels per L
HEAD, BLACK, TRAIL = (140, 0, 0), (15, 15, 15), (200, 30, 30)


def _pixel(xy, centre):
    """(column, row) of points xy in a frame centred on ``centre``, +y up (row 0 is the top)."""
    xy = np.atleast_2d(xy)
    return np.stack([SIZE / 2 + (xy[:, 0] - centre[0]) * SCALE, SIZE / 2 - (xy[:, 1] - centre[1]) * SCALE], axis=1)


def _where(frame, colour):
    """(column, row) of the pixels of exactly ``colour``."""
    rows, cols = np.nonzero(np.all(frame == np.array(colour, np.uint8), axis=-1))
    return np.stack([cols, rows], axis=1).astype(float)


def _distance_to_polyline(points, line):
    """Distance of each point (P, 2) to the polyline (M, 2)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("pmk,mk->pm", points[:, None] - a[None], ab) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None] - nearest) ** 2).sum(-1)).min(axis=1)


def _rendered_episode(steps, theta, position, action):
    env = gym.make("Viscotaxis-v0", render_mode="rgb_array").unwrapped
    _, info = env.reset(seed=0, options={"theta": theta, "position": position})
    coms = [np.array(position, float), info["com"]]
    for _ in range(steps):
        *_, info = env.step(np.array([action], np.float32))
        coms.append(info["com"])
    return env, env.render(), np.array(coms)


def test_frame_field_is_drawn_the_right_way_up():
    """Viscotaxis-v0's viscosity rises with +y: the top rows are the high-viscosity (red) end of
    RdYlBu_r, the bottom rows the low (blue) end; every row at the frame's left and right edges has
    the colour of ln eta at its height, from the colour map and the field written out (or that
    colour darkened on a contour line)."""
    import matplotlib

    from viscogym.envs.render import Renderer

    env, frame, _ = _rendered_episode(0, 1.0, (0.3, 0.2), 0.0)
    assert frame.shape == (SIZE, SIZE, 3)
    centre = env.swimmers.pos[0].mean(axis=0)
    y = centre[1] + (SIZE / 2 - (np.arange(SIZE) + 0.5)) / SCALE       # the height of each row
    log_eta = viscotaxis_log_eta(y)
    u = np.clip(log_eta / Renderer.LOG_ETA_SPAN, -1, 1) / 2 + 0.5     # [-span, span] onto the colour map
    pale = 255 * (0.55 * matplotlib.colormaps["RdYlBu_r"](u)[:, :3] + 0.45)
    for col in (2, SIZE - 3):
        got = frame[:, col].astype(float)
        plain = np.abs(got - pale).max(axis=1) <= 4
        contour = np.abs(got - 0.8 * pale).max(axis=1) <= 4
        assert np.mean(plain | contour) == 1.0, np.flatnonzero(~(plain | contour))
        assert np.mean(plain) > 0.9
    top, bottom = frame[:20, :20].reshape(-1, 3).astype(int), frame[-40:-25, :10].reshape(-1, 3).astype(int)
    assert np.all(top[:, 0] > top[:, 2] + 30)          # red-ish (pale): eta = 2.3 eta0
    assert np.all(bottom[:, 2] > bottom[:, 0] + 20)    # blue-ish (pale): eta = 0.55 eta0
    assert log_eta[0] > 0.5 and log_eta[-1] < -0.5


def test_frame_head_flagellum_and_trail_are_where_the_swimmer_is():
    """The head (dark red) is drawn at bead 0, the flagellum (black) through the beads and the trail
    (red) along the centres of mass since the reset, in a view centred on the swimmer."""
    env, frame, coms = _rendered_episode(6, 1.0, (0.3, 0.2), 0.5)
    pos = env.swimmers.pos[0]
    centre = pos.mean(axis=0)
    assert np.allclose(centre, coms[-1], atol=1e-12)            # centred on the centre of mass
    beads = _pixel(pos, centre)
    head = _where(frame, HEAD)
    assert len(head) > 30
    assert np.abs(head.mean(axis=0) - beads[0]).max() < 1.0, (head.mean(axis=0), beads[0])
    assert np.hypot(*(head - beads[0]).T).max() <= 4.8            # a disk of radius 4 px at bead 0
    # away from the head every bead lies on black pixels
    far = np.hypot(*(beads - beads[0]).T) > 6
    assert far.sum() > 20
    for c, r in np.rint(beads[far]).astype(int):
        assert tuple(frame[r, c]) == BLACK, (c, r)
    black = _where(frame, BLACK)
    black = black[black[:, 1] < SIZE * 0.9]                      # not the scale bar
    assert _distance_to_polyline(black, beads).max() <= 3.5
    # the trail: where the swimmer has been
    trail = _pixel(coms, centre)
    assert np.hypot(*(trail[0] - trail[-1])) > 40                # it moved some 0.6 L: a long trail
    red = _where(frame, TRAIL)
    assert len(red) > 40
    assert _distance_to_polyline(red, trail).max() <= 1.8
    samples = np.concatenate([np.linspace(a, b, 20, endpoint=False) for a, b in itertools.pairwise(trail)])
    visible = _distance_to_polyline(samples, beads) > 5          # not under the flagellum
    assert visible.sum() > 40
    near = [np.hypot(*(red - p).T).min() <= 1.5 for p in samples[visible]]
    assert np.mean(near) > 0.95
    assert np.hypot(*(red - trail[0]).T).min() <= 1.5            # it starts at the start position


def test_vector_env_frames_are_the_single_envs_frames():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, render_mode="rgb_array", render_size=128)
    venv.reset(seed=3)
    acts = actions(2, 2)
    for a in acts:
        venv.step(a)
    frames = venv.render()
    for i in range(2):
        env = gym.make("Viscotaxis-v0", render_mode="rgb_array", render_size=128)
        env.reset(seed=3 + i)
        for a in acts[:, i]:
            env.step(a)
        assert np.array_equal(frames[i], env.render())
    assert not np.array_equal(frames[0], frames[1])
