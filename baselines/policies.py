"""The hand-made policies for the Viscotaxis environments, and trained agents behind the same calls.

Each hand-made policy is a :class:`~baselines.steering.Policy` (the interface: ``reset``,
``act_batch``, ``reset_envs``, ``act``; see :mod:`baselines.steering`); the landscape's climber is
in :mod:`baselines.landscape`. The first call after a reset must be on the reset observation.
``info`` (the env's info dict, or the vector env's infos) may be passed to every call; only the
privileged :class:`OracleSteering` reads it (the true gradient direction), every other policy uses
the observations alone.

A trained stable-baselines3 model is a :class:`SB3Agent` instead: it acts on the observations of
its training wrapper stack (:func:`baselines.wrappers.make_vec_env`), not on the raw ones.

Observation: (cos theta, sin theta, ln(eta / eta0)), theta the beat-averaged heading of the beat
just finished. Action: C0 L = c0_max * action for the next beat; C0 < 0 turns anticlockwise, about
0.097 rad per beat at |action| = 1 with c0_max = 0.3 (``viscogym measure`` of the viscotaxis
scene, uniform field, C0 L = -0.3: Omega tau = +0.0973).
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from .steering import GRADIENT_UP, Policy, heading, steer  # noqa: F401  (the interface, re-exported)


class Passive(Policy):
    """Action 0 always: C0 = 0, pure viscotaxis."""

    name = "passive"
    observations = None

    def _act(self, obs, info):
        return np.zeros(obs.shape[0])


class HeadingSteering(Policy):
    """Steer towards a known direction (default +y, the gradient of Viscotaxis-v0), then hold.

    The largest useful C0 is the full c0_max (|action| = 1): it is the fastest turn the action allows,
    and the speed barely changes with C0 (0.1466 vs 0.1470 L/beat at C0 L = +-0.3). The saturated
    proportional law of :func:`steer` turns at full rate while the heading error exceeds ``gain``,
    then eases in; inside ``deadband`` it returns 0 and passive viscotaxis keeps the heading.
    """

    name = "heuristic"

    def __init__(self, direction: float = GRADIENT_UP, gain: float = 0.3, deadband: float = 0.0):
        super().__init__()
        self.direction, self.gain, self.deadband = float(direction), float(gain), float(deadband)

    def _target(self, obs, info):
        return self.direction

    def _act(self, obs, info):
        return steer(heading(obs), self._target(obs, info), self.gain, self.deadband)


class OracleSteering(HeadingSteering):
    """:class:`HeadingSteering` towards the TRUE gradient direction read from ``info["direction"]``.

    Privileged (it sees what the agent cannot): an upper reference for ViscotaxisRandomGradient-v0
    and ViscotaxisEgocentric-v0, not a baseline of what can be learnt. The heading comes from the
    observation when it is the compass observation (cos theta, sin theta, ln eta: 3 values), else
    (the egocentric observation, which has no angle) from ``info["theta"]``, the beat-averaged
    heading the compass observation is made of: privileged as well.
    """

    name = "oracle"
    observations = None

    def _target(self, obs, info):
        if info is None or "direction" not in info:
            raise ValueError("OracleSteering needs the env's info (its 'direction')")
        return np.asarray(info["direction"], dtype=np.float64).reshape(-1)

    def _act(self, obs, info):
        if obs.shape[1] == 3:
            theta = heading(obs)
        elif info is not None and "theta" in info:
            theta = np.asarray(info["theta"], dtype=np.float64).reshape(-1)
        else:
            raise ValueError("OracleSteering: an observation without a compass needs the env's info ('theta')")
        return steer(theta, self._target(obs, info), self.gain, self.deadband)


@functools.lru_cache(maxsize=1)
def _speed_table() -> tuple[np.ndarray, np.ndarray, float]:
    """(log10 Sp^4 nodes, passive speed there, L/tau, and the scene's log10 Sp^4) of the tasks'
    flagellum (``envs/viscotaxis.toml``), from its calibration table (C0 = 0)."""
    from viscogym.simulation import load_scene
    from viscogym.simulation.rates import find_table, table_axis

    scene = load_scene("viscotaxis")
    table = find_table(scene)
    zero = int(np.argmin(np.abs(table_axis(table, "c0"))))
    return table_axis(table, "log10_sp4"), np.asarray(table["speed"], dtype=float)[:, zero], math.log10(scene.flagellum.sp4)


def own_speed(log_eta) -> np.ndarray:
    """The passive speed (L/tau) of the tasks' flagellum where ln(eta / eta0) = ``log_eta``: its
    calibration table at log10(Sp^4 eta / eta0), linear between the nodes, held beyond them."""
    sigma, speed, base = _speed_table()
    return np.interp(base + np.asarray(log_eta, dtype=float) / math.log(10.0), sigma, speed)


class SensingSteering(Policy):
    """Estimate the gradient from the viscosity sensed along the path, then steer up it (no oracle).

    It uses only the observations and what the swimmer knows of itself, its speed at each viscosity.
    Dead reckoning: the path starts at p = 0 at the reset observation and advances by
    v(eta) (cos theta, sin theta) per beat, theta the observed beat-averaged heading and v(eta) the
    passive speed of the tasks' flagellum at the sensed eta (:func:`own_speed`: the calibration
    table, 0.147 L/tau at eta0, 0.092 at 10 eta0; ``speed`` = a number assumes that speed instead).
    A constant speed overestimates the path as the swimmer climbs and slows (up to 0.1.0, in the
    linear field, a constant 0.147 was used: after 40 beats in the exponential field it left the
    estimate 11 degrees off on average, against 0.9 with v(eta)). ln eta is linear in position in the gradient tasks (ln eta = alpha r . d), so a running
    least-squares fit ln eta ~ c + g . p of the sensed ln eta = obs[2] on the dead-reckoned positions
    estimates the gradient vector g, and its direction atan2(g_y, g_x) is the target of the
    proportional law of :func:`steer`.

    A straight path says nothing about the gradient across it, so the fit is trusted only once the
    path has bent enough: the scatter of the dead-reckoned positions must reach ``min_spread`` L^2
    across its narrowest direction (the smaller eigenvalue of sum (p - mean)(p - mean)^T, the
    information of the fit across the path; it never decreases). Until then (the first beats) the
    swimmer explores: it swims straight for ``straight_beats`` beats (the change of eta along the
    initial heading), then turns at full rate (``explore_action``; -1 turns anticlockwise) if ln eta
    fell along the way and gently (``explore_action * gentle``) if it rose, so a swimmer already
    heading up the gradient keeps most of its heading while it gathers the cross-path information.
    """

    name = "sensing"

    def __init__(self, speed: float | None = None, gain: float = 0.3, min_spread: float = 0.002,
                 straight_beats: int = 2, explore_action: float = -1.0, gentle: float = 0.5,
                 ridge: float = 1e-9):
        super().__init__()
        self.speed = None if speed is None else float(speed)
        self.gain, self.min_spread = float(gain), float(min_spread)
        self.straight_beats, self.explore_action, self.gentle = int(straight_beats), float(explore_action), float(gentle)
        self.ridge = float(ridge)

    def reset(self, num_envs: int = 1) -> None:
        super().reset(num_envs)
        n = self.num_envs
        self.beats = np.zeros(n, dtype=np.int64)     # observations seen this episode
        self.pos = np.zeros((n, 2))                   # dead-reckoned position of the last observation
        self.gram = np.zeros((n, 3, 3))               # sum phi phi^T, phi = (1, x, y)
        self.rhs = np.zeros((n, 3))                   # sum phi ln eta
        self.eta0 = np.zeros(n)                       # ln eta sensed at the reset observation
        self.trusted = np.zeros(n, dtype=bool)
        self.gradient = np.zeros((n, 2))              # the latest estimate of g (grad ln eta, 1 / L)

    def reset_envs(self, mask) -> None:
        m = np.asarray(mask, dtype=bool)
        self.beats[m] = 0
        self.pos[m] = 0.0
        self.gram[m] = 0.0
        self.rhs[m] = 0.0
        self.eta0[m] = 0.0
        self.trusted[m] = False
        self.gradient[m] = 0.0

    def _act(self, obs, info):
        theta = heading(obs)
        eta = obs[:, 2].astype(np.float64)          # ln eta: linear in position
        first = self.beats == 0
        speed = own_speed(eta) if self.speed is None else self.speed
        step = np.asarray(speed)[..., None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        self.pos = np.where(first[:, None], 0.0, self.pos + step)
        self.eta0 = np.where(first, eta, self.eta0)
        phi = np.concatenate([np.ones((len(eta), 1)), self.pos], axis=1)
        self.gram += phi[:, :, None] * phi[:, None, :]
        self.rhs += phi * eta[:, None]
        self.beats += 1

        n = self.gram[:, 0, 0]
        mean = self.gram[:, 0, 1:] / n[:, None]
        scatter = self.gram[:, 1:, 1:] - n[:, None, None] * mean[:, :, None] * mean[:, None, :]
        tr = scatter[:, 0, 0] + scatter[:, 1, 1]
        det = scatter[:, 0, 0] * scatter[:, 1, 1] - scatter[:, 0, 1] * scatter[:, 1, 0]
        smallest = 0.5 * tr - np.sqrt(np.maximum(0.25 * tr * tr - det, 0.0))
        self.trusted |= smallest >= self.min_spread

        a = self.gram + self.ridge * np.diag([0.0, 1.0, 1.0])[None]
        w = np.linalg.solve(a, self.rhs[:, :, None])[:, :, 0]
        self.gradient = w[:, 1:]
        target = np.arctan2(self.gradient[:, 1], self.gradient[:, 0])

        rising = eta >= self.eta0
        explore = np.where(self.beats <= self.straight_beats, 0.0,
                           np.where(rising, self.gentle * self.explore_action, self.explore_action))
        return np.where(self.trusted, steer(theta, target, self.gain), explore)


class Klinotaxis(Policy):
    """Steering from temporal sensing alone, for ViscotaxisEgocentric-v0 (no compass): obs[3] is the
    climb of the last beat (100 x its change of ln eta).

    Straight (action 0) while the climb is positive and at least ``keep`` x the best climb
    remembered (the best fades by ``fade`` per beat, so a gradient that weakens as the swimmer
    climbs does not set off turns). Otherwise it turns at full rate, and when two turning beats in a
    row see the climb fall it reverses the turn: the climb is cos(heading - gradient), so turning
    the way that raises it swings the heading onto the gradient. A run-and-turn rule of the kind
    cells use (klinotaxis), with three numbers of memory per swimmer.
    """

    name = "klinotaxis"
    observations = ("egocentric",)

    def __init__(self, keep: float = 0.9, fade: float = 0.99):
        super().__init__()
        self.keep, self.fade = keep, fade

    def reset(self, num_envs: int = 1) -> None:
        super().reset(num_envs)
        self.best = np.zeros(self.num_envs)
        self.previous = np.zeros(self.num_envs)
        self.turn = np.zeros(self.num_envs)         # the action of the last beat: -1, 0 or +1

    def reset_envs(self, mask) -> None:
        mask = np.asarray(mask, dtype=bool)
        self.best[mask], self.previous[mask], self.turn[mask] = 0.0, 0.0, 0.0

    def _act(self, obs, info):
        climb = obs[:, 3].astype(np.float64)
        self.best = np.maximum(self.best * self.fade, climb)
        straight = (climb > 0.0) & (climb >= self.keep * self.best)
        worse = (self.turn != 0.0) & (climb < self.previous)
        turn = np.where(self.turn == 0.0, -1.0, np.where(worse, -self.turn, self.turn))
        self.turn = np.where(straight, 0.0, turn)
        self.previous = climb
        return self.turn.copy()


class SB3Agent:
    """A trained stable-baselines3 (or sb3-contrib RecurrentPPO) model with the hyperparameters it
    was trained with; deterministic actions.

    Not a :class:`Policy`: it does not act on the env's raw observations but on those of the
    wrapper stack of its hyperparameter section (``config``), which :meth:`make_env` builds with
    :func:`baselines.wrappers.make_vec_env`, the function training builds its env with
    (features of :class:`~baselines.wrappers.VecSensedFeatures`, SB3's ``VecFrameStack``).
    :func:`baselines.evaluation.rollout` drives that VecEnv, on the same seeded episodes as the
    hand-made policies. A recurrent model keeps its LSTM state per environment and restarts it at
    each episode start (``episode_start``).
    """

    def __init__(self, model, config: dict | None = None, name: str = "ppo"):
        self.model = model
        self.config = dict(config or {})
        self.name = name
        self.recurrent = hasattr(model.policy, "lstm_actor")
        self.state = None

    @classmethod
    def load(cls, path: str | Path, name: str | None = None, meta_path: str | Path | None = None,
             device: str = "cpu", trust_pickle: bool = False, env_id: str | None = None) -> "SB3Agent":
        """Load the model ``path`` (.zip) with the training metadata ``meta_path`` (default: the .json
        next to it, as in ``baselines/trained/<env-id>/seed<k>.{zip,json}``; a run directory's
        ``model.json`` otherwise), written by :mod:`baselines.train`: its ``env_id`` and ``config``
        (the algorithm, the policy and the wrapper stack).

        The model is rebuilt from that metadata and only the zip's ``policy.pth`` is read
        (:func:`baselines.checkpoint.load_model`): nothing in the zip is unpickled. A zip without
        that metadata is refused unless ``trust_pickle``, which loads it with stable-baselines3's own
        loader: that unpickles the zip's ``data``, which runs any code a crafted file carries.

        The metadata's ``env_id`` must be one of viscogym's registered ids (gymnasium would import
        the module of a ``"module:Id"``, code named by the file) and, if ``env_id`` is given, that one.
        """
        from viscogym.utils import files

        from .checkpoint import load_model
        from .metadata import check_metadata, checked_env_id
        from .algorithms import algo_class

        path = Path(path).with_suffix(".zip")
        if meta_path is None:
            meta_path = path.with_suffix(".json")
            if not meta_path.exists():
                meta_path = path.parent / "model.json"
        meta_path = Path(meta_path)
        meta = files.read_json(meta_path, "agent metadata") if meta_path.exists() else {}
        if meta_path.exists() and not trust_pickle:
            check_metadata(meta, meta_path)       # types, sizes and the env id, before a model is built
        cfg = meta.get("config") or {} if isinstance(meta, dict) else {}
        if trust_pickle:
            model = algo_class(cfg.get("algo", "ppo")).load(str(path), device=device)
        elif meta.get("env_id") and cfg:
            model = load_model(path, checked_env_id(meta["env_id"], meta_path, env_id), cfg, device, meta_path.name)
        else:
            raise ValueError(f"{path}: no training metadata of baselines.train ({meta_path.name} with env_id and "
                             f"config) to rebuild it from; loading it as stable-baselines3 does unpickles it, "
                             f"which runs any code in the file: only for a file you trust, trust_pickle=True "
                             f"(--trust-pickle)")
        return cls(model, cfg, name=name or path.stem)

    def make_env(self, env_id: str, num_envs: int, seed: int | None = None, trained_env_kwargs: bool = True,
                 **env_kwargs):
        """The agent's VecEnv: the training wrapper stack of its config with ``num_envs``
        sub-environments (sub-environment i reset with ``seed + i``) and ``env_kwargs``, over the
        ``env_kwargs`` the agent was trained with; ``trained_env_kwargs=False`` leaves those out
        (the task ``env_id`` itself, as every evaluation runs it)."""
        from .wrappers import make_vec_env

        cfg = self.config if trained_env_kwargs else {**self.config, "env_kwargs": None}
        return make_vec_env(env_id, cfg, n_envs=num_envs, seed=seed, **env_kwargs)

    def reset(self) -> None:
        """Forget the recurrent state (new episodes everywhere)."""
        self.state = None

    def predict(self, obs, episode_start) -> np.ndarray:
        """Deterministic actions for the wrapped observations ``obs``; ``episode_start`` marks the
        environments whose observation is the first of an episode."""
        if self.recurrent:
            action, self.state = self.model.predict(obs, state=self.state, episode_start=episode_start,
                                                    deterministic=True)
        else:
            action, _ = self.model.predict(obs, deterministic=True)
        return action


def make(name: str) -> Policy:
    """A hand-made policy by name: ``passive``, ``heuristic`` (towards +y), ``sensing``, ``oracle``
    (privileged), ``klinotaxis`` (ViscotaxisEgocentric-v0), ``landscape`` (ViscotaxisLandscape-v0,
    :mod:`baselines.landscape`)."""
    from .landscape import LandscapeClimbing

    table = {"passive": Passive, "heuristic": HeadingSteering, "sensing": SensingSteering, "oracle": OracleSteering,
             "klinotaxis": Klinotaxis, "landscape": LandscapeClimbing}
    if name not in table:
        raise ValueError(f"unknown policy {name!r}; choose from {', '.join(table)}")
    return table[name]()
