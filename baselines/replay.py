"""Replay a policy or a trained agent and write its frames as a video (.mp4), an animation (.gif) or
a frame strip (.png: ``--strip`` frames evenly spaced in time, side by side).

    python -m baselines.replay --env Viscotaxis-v0 --agent baselines/trained/Viscotaxis-v0/seed0.zip --out seed0.mp4
    python -m baselines.replay --env ViscotaxisLandscape-v0 --policy passive --episodes 3 --out passive.gif

``--episodes n`` swimmers (episode i reset with seed + i, as in the evaluation) are drawn side by
side, one frame per beat (the env's rgb_array frames: field, trail, flagellum), for ``--beats``
beats or until every episode has ended (an ended episode keeps its last frame). A trained agent acts
on the wrapper stack it was trained on and is loaded without unpickling (``SB3Agent.load``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from baselines.cli import OneLineParser
from baselines.evaluation import EVAL_SEED
from viscogym.utils import files
from viscogym.utils.shell import as_one_line

MAX_SIZE = 2048
MAX_BEATS = 100_000
MAX_FPS = 120
"""Highest frame rate of a video (frames per second)."""
FRAME_MEMORY_LIMIT = 2 * 2**30
"""Most bytes of frames a .gif or .png strip may hold at once (a .mp4 is streamed to its encoder)."""


def _tile(frames) -> np.ndarray:
    return np.concatenate([np.asarray(f) for f in frames], axis=1)


def policy_frames(env_id: str, name: str, episodes: int, seed: int, beats: int | None, size: int) -> list[np.ndarray]:
    """Frames of the hand-made policy ``name`` on ``episodes`` native-vector-env episodes."""
    return list(iter_policy_frames(env_id, name, episodes, seed, beats, size))


def agent_frames(env_id: str, path: Path, episodes: int, seed: int, beats: int | None, size: int) -> list[np.ndarray]:
    """Frames of the trained agent ``path`` on its wrapper stack, ``episodes`` episodes."""
    return list(iter_agent_frames(env_id, path, episodes, seed, beats, size))


def iter_policy_frames(env_id: str, name: str, episodes: int, seed: int, beats: int | None, size: int):
    """:func:`policy_frames` one frame at a time (a video is streamed to its encoder, never held); an
    unknown policy, or one that cannot read the env's observation, is a ValueError at once."""
    import viscogym  # noqa: F401  (registers the ids)
    from baselines import policies
    from baselines.evaluation import policy_env

    policy = policies.make(name)
    env = policy_env(policy, env_id, episodes, render_mode="rgb_array", render_size=size)
    return _policy_frames(env, policy, episodes, seed, beats)


def _policy_frames(env, policy, episodes: int, seed: int, beats: int | None):
    policy.reset(episodes)
    obs, info = env.reset(seed=seed)
    last = list(env.render())
    done = np.zeros(episodes, dtype=bool)
    yield _tile(last)
    for _ in range(beats or env.engine.max_beats):
        obs, _, term, trunc, info = env.step(policy.act_batch(obs, info))
        now = env.render()
        last = [last[i] if done[i] else now[i] for i in range(episodes)]
        done |= term | trunc
        yield _tile(last)
        if done.all():
            break
    env.close()


def iter_agent_frames(env_id: str, path: Path, episodes: int, seed: int, beats: int | None, size: int):
    """:func:`agent_frames` one frame at a time."""
    from baselines.policies import SB3Agent

    agent = SB3Agent.load(path, env_id=env_id)
    venv = agent.make_env(env_id, episodes, seed=seed, trained_env_kwargs=False, render_mode="rgb_array",
                          render_size=size)
    obs = venv.reset()
    agent.reset()
    start = np.ones(episodes, dtype=bool)
    last = list(venv.get_images())
    done = np.zeros(episodes, dtype=bool)
    yield _tile(last)
    limit = beats or venv.get_attr("engine")[0].max_beats
    for _ in range(limit):
        obs, _, dones, _ = venv.step(agent.predict(obs, start))
        start = dones
        now = venv.get_images()           # after an autoreset: the new episode's start, kept out below
        last = [last[i] if (done[i] or dones[i]) else now[i] for i in range(episodes)]
        done |= dones
        yield _tile(last)
        if done.all():
            break
    venv.close()


def write(frames: list[np.ndarray], out: Path, fps: int, strip: int = 5) -> Path:
    """Write ``frames`` to ``out`` (.mp4 through imageio's ffmpeg plugin, imageio-ffmpeg; .gif and
    the .png strip of ``strip`` frames through Pillow), via a temporary name."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = files.temporary_name(out, ".part" + out.suffix)
    try:
        _write(frames, out, tmp, fps, strip)
    except BaseException:              # an error, Ctrl-C, SIGTERM: no partial file is left
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(out)
    return out


def _write(frames, out: Path, tmp: Path, fps: int, strip: int) -> None:
    if out.suffix != ".mp4":
        frames = list(frames)
    if out.suffix == ".png":
        from PIL import Image

        picks = np.unique(np.round(np.linspace(0, len(frames) - 1, strip)).astype(int))
        gap = np.full((frames[0].shape[0], 4, 3), 255, dtype=np.uint8)
        row = [part for k in picks for part in (frames[k], gap)][:-1]
        Image.fromarray(np.concatenate(row, axis=1)).save(tmp, format="PNG", optimize=True)
    elif out.suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(tmp, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0,
                       optimize=True)
    else:
        import imageio.v2 as imageio

        # H.264 in yuv420p (what common players read), libx264's own defaults (preset medium, crf 23:
        # quality=None, as moviepy wrote it); macro_block_size=2: yuv420p needs even sides, any even
        # size is kept as it is
        writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                                    quality=None, macro_block_size=2, ffmpeg_log_level="error")
        try:
            for f in frames:
                writer.append_data(np.asarray(f, dtype=np.uint8))
        except BaseException:          # imageio's `with` leaves ffmpeg running on an error: stop it first
            try:
                writer.close()
            except Exception:
                pass
            raise
        writer.close()


def main(argv=None) -> int:
    from viscogym.registration import ENVIRONMENTS
    from viscogym.utils.shell import stop_on_sigterm

    stop_on_sigterm()                  # as Ctrl-C: the encoder stopped, no partial file left

    p = OneLineParser(prog="python -m baselines.replay", description=__doc__.splitlines()[0])
    p.add_argument("--env", required=True, choices=sorted(ENVIRONMENTS), metavar="ID")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--agent", type=Path, help="a trained agent (.zip with its .json beside it)")
    who.add_argument("--policy", help="a hand-made policy (passive, heuristic, sensing, oracle, klinotaxis, ...)")
    p.add_argument("--episodes", type=int, default=1, choices=range(1, 9), metavar="1..8")
    p.add_argument("--seed", type=int, default=EVAL_SEED)
    p.add_argument("--beats", type=int, default=None, help="at most this many beats (default: the episode length)")
    p.add_argument("--size", type=int, default=320, help="pixels per episode (even)")
    p.add_argument("--fps", type=int, default=10, help=f"frames per second of a .mp4 or .gif, 1 to {MAX_FPS} (default 10)")
    p.add_argument("--strip", type=int, default=None, choices=range(2, 13), metavar="2..12",
                   help="frames of a .png strip (default 5)")
    p.add_argument("--out", type=Path, required=True, help=".mp4, .gif or .png (a frame strip)")
    args = p.parse_args(argv)
    if args.out.suffix not in (".mp4", ".gif", ".png"):
        p.error(f"--out {args.out}: expected a .mp4, .gif or .png file name")
    if not 1 <= args.fps <= MAX_FPS:
        p.error(f"--fps {args.fps}: expected a whole number from 1 to {MAX_FPS}")
    if args.strip is not None and args.out.suffix != ".png":
        p.error(f"--strip {args.strip}: only for a .png strip, not a {args.out.suffix}")
    if args.beats is not None and args.beats < 1:
        p.error(f"--beats {args.beats}: expected a whole number >= 1")
    if not (16 <= args.size <= MAX_SIZE and args.size % 2 == 0):
        p.error(f"--size {args.size}: expected an even number of pixels from 16 to {MAX_SIZE}")
    if args.beats is not None and args.beats > MAX_BEATS:
        p.error(f"--beats {args.beats}: expected at most {MAX_BEATS}")
    if args.out.suffix != ".mp4":        # a .gif or a .png strip needs every frame at once: estimated first
        import gymnasium as gym

        import viscogym  # noqa: F401

        beats = args.beats or gym.spec(args.env).max_episode_steps or MAX_BEATS
        need = (beats + 1) * args.size ** 2 * args.episodes * 3
        if need > FRAME_MEMORY_LIMIT:
            p.error(f"--out {args.out}: {beats + 1} frames of {args.episodes} x {args.size}^2 pixels need "
                    f"{need / 2**30:.1f} GiB held at once; allowed: {FRAME_MEMORY_LIMIT / 2**30:g} GiB (a .mp4 is "
                    "streamed, or fewer --beats, --episodes or a smaller --size)")
    try:
        files.output_file(args.out, "--out")
        if args.agent:
            frames = iter_agent_frames(args.env, args.agent, args.episodes, args.seed, args.beats, args.size)
        else:
            frames = iter_policy_frames(args.env, args.policy, args.episodes, args.seed, args.beats, args.size)
        counted = _Counted(frames)
        write(counted, args.out, args.fps, args.strip or 5)
    except (ValueError, files.OutputError) as exc:     # files.UserFileError too
        print(f"{p.prog}: error: {as_one_line(exc)}", file=sys.stderr)
        return 2
    print(f"{args.out}: {counted.n} frames")
    return 0


class _Counted:
    """An iterable of frames that counts what it gave."""

    def __init__(self, frames):
        self.frames, self.n = frames, 0

    def __iter__(self):
        for f in self.frames:
            self.n += 1
            yield f


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.replay", main))
