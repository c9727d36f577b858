"""Trained models and training checkpoints, loaded without unpickling.

A stable-baselines3 zip keeps most of the model in its ``data`` entry, where everything that is not
plain JSON is a cloudpickle: ``PPO.load`` unpickles it, so loading a crafted zip runs the code it
names. This project never reads that entry. A model is rebuilt from the project's own JSON config
(``seed<k>.json``, ``model.json``, ``run.json``) and the spaces of its env, and only the zip's
tensors are read, with ``torch.load(..., weights_only=True)``: ``policy.pth``, and to resume
training every other ``.pth`` (the optimizers, and SAC's entropy coefficient in
``pytorch_variables.pth``; :func:`load_model`, :func:`read_checkpoint`).

A checkpoint is an SB3 zip (``model.save``) with two more entries written by :func:`save_checkpoint`:
``viscogym/state.json`` and ``viscogym/arrays.npz`` (read with ``allow_pickle=False``). They hold
what a resume needs to continue exactly where the run stopped: the counters, the random generators
of python, numpy and torch, the last observations, the replay buffer of an off-policy algorithm
(SAC), and the whole state of the training VecEnv, so the episodes in flight go on. The env's state
is every numpy array, numpy generator and plain value (number, string, None, list of them) in the
attributes of the wrapper stack and of the viscogym, baselines and SB3 vec_env objects it reaches
(:func:`env_state`).
"""
from __future__ import annotations

import contextlib
import io
import json
import operator
import os
import random
import signal
import threading
import zipfile
from pathlib import Path

import numpy as np

STATE_JSON = "viscogym/state.json"
STATE_ARRAYS = "viscogym/arrays.npz"
FORMAT = 1
STATE_JSON_LIMIT = 64 * 2**20
STATE_ARRAYS_LIMIT = 4 * 2**30
"""Largest unpacked resume state of a checkpoint (bytes): a SAC replay buffer of 300,000 transitions of
48 features is about 120 MB."""
_WALKED = ("viscogym.", "baselines.", "stable_baselines3.common.vec_env.")
_PLAIN = (bool, int, float, str, type(None))
REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
"""The arrays of an off-policy algorithm's replay buffer that a checkpoint holds (with pos and full)."""


# ------------------------------------------------------------------------------------ tensors
TENSOR_LIMIT = 1 << 30
"""Largest unpacked ``<name>.pth`` entry read (bytes): the widest network the metadata allows (8 layers
of 4096) holds about 0.5 GB of float32 weights."""


def read_tensors(path: str | Path, names=("policy",), device: str = "cpu", what: str = "model zip") -> dict:
    """The state dicts ``<name>.pth`` of the SB3 zip ``path``, read with ``weights_only=True``. A path
    that is not a regular zip, a missing entry, an entry that would unpack beyond TENSOR_LIMIT
    (checked before it is unpacked), or one that is not a dict of weights is one ValueError line
    starting with ``what`` and the path."""
    import torch

    from viscogym.utils import files

    out = {}
    with files.open_zip(path, what) as zf:
        for name in names:
            entry = f"{name}.pth"
            if entry not in zf.namelist():
                raise ValueError(f"{what} {path}: not a stable-baselines3 zip with a {entry} (it holds "
                                 f"{', '.join(zf.namelist()[:6]) or 'nothing'})")
            size = zf.getinfo(entry).file_size
            if size > TENSOR_LIMIT:
                raise ValueError(f"{what} {path}: {entry} unpacks to {size:,} bytes; allowed: at most {TENSOR_LIMIT:,}")
            try:
                value = torch.load(io.BytesIO(zf.read(entry)), map_location=device, weights_only=True)
            except Exception as err:    # weights-only refuses anything else (a pickle of objects, a torn file)
                first = (str(err).splitlines() or [""])[0][:120]
                raise ValueError(f"{what} {path}: {entry} is not a file of weights ({type(err).__name__}: {first})") from None
            if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
                raise ValueError(f"{what} {path}: {entry} holds a {type(value).__name__}; expected a state dict")
            out[name] = value
    return out


def build_model(cfg: dict, venv, seed: int | None = None, device: str = "cpu"):
    """A new model of the config's algorithm and policy on ``venv`` (its spaces and env count)."""
    from .algorithms import algo_class, algo_kwargs

    return algo_class(cfg)(cfg["policy"], venv, seed=seed, device=device, verbose=0, **algo_kwargs(cfg))


def load_model(path: str | Path, env_id: str, cfg: dict, device: str = "cpu", described_by: str = "its metadata"):
    """The trained model of ``path`` (.zip) rebuilt from its training config: a new model on the
    config's wrapper stack of ``env_id`` with the zip's ``policy.pth`` loaded; nothing unpickled."""
    from .wrappers import make_vec_env

    params = read_tensors(path, device=device)["policy"]
    venv = make_vec_env(env_id, cfg)
    try:
        model = build_model(cfg, venv, device=device)
    finally:
        venv.close()
    try:
        model.policy.load_state_dict(params)
    except RuntimeError as exc:            # torch lists every mismatch on lines of their own
        detail = next((line.strip() for line in str(exc).splitlines()[1:] if line.strip()), str(exc))
        raise ValueError(f"{path}: its policy.pth does not fit the network {described_by} describes ({detail})") from None
    check_finite_weights(model.policy, path)
    model.env = None                       # as PPO.load(path) without an env
    return model


def check_finite_weights(weights, where) -> None:
    """ValueError naming the first tensor of ``weights`` (a torch module or a state dict) holding NaN or
    infinity."""
    import torch

    tensors = weights.state_dict() if hasattr(weights, "state_dict") else weights
    bad = [n for n, t in tensors.items() if t.is_floating_point() and not torch.isfinite(t).all()]
    if bad:
        raise ValueError(f"{where}: non-finite weights in {bad[0]}")


# -------------------------------------------------------------------------------- env state
def _namedtuple(value) -> bool:
    return isinstance(value, tuple) and hasattr(value, "_fields")


def _walked(value) -> bool:
    module = type(value).__module__ or ""
    return (module.startswith(_WALKED) and not hasattr(type(value), "model_fields")     # not a pydantic scene
            and (_namedtuple(value) or hasattr(value, "__dict__")))


def _leaf(value) -> bool:
    if isinstance(value, (np.ndarray, np.generic)):
        return value.dtype != object
    if isinstance(value, (np.random.Generator, *_PLAIN)):
        return True
    return isinstance(value, list) and all(isinstance(v, (np.random.Generator, *_PLAIN)) for v in value)


def _slots(root) -> dict:
    """key -> (owner, attribute name, value, parent) of every state value reachable from ``root``
    (attribute paths, each object visited once, depth first); ``parent`` is (object, attribute) of
    a namedtuple owner, whose fields are replaced through it (None otherwise)."""
    seen, out = set(), {}

    def walk(obj, prefix, parent):
        if id(obj) in seen:
            return
        seen.add(id(obj))
        items = obj._asdict().items() if _namedtuple(obj) else list(vars(obj).items())
        for name, value in items:
            if _leaf(value) and (not _namedtuple(obj) or isinstance(value, np.ndarray)):
                out[prefix + name] = (obj, name, value, parent if _namedtuple(obj) else None)
            elif _walked(value):
                walk(value, f"{prefix}{name}.", (obj, name))

    walk(root, "", None)
    return out


def _generator_state(g):
    return None if g is None else {"generator": g.bit_generator.state}


BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
"""numpy's bit generators a checkpoint may name (nothing else is looked up in np.random)."""


def _generator(state: dict, current=None):
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in BIT_GENERATORS:
        raise ValueError(f"generator state names {str(name)[:40]!r}; allowed: {', '.join(BIT_GENERATORS)}")
    if isinstance(current, np.random.Generator) and type(current.bit_generator).__name__ == state["bit_generator"]:
        current.bit_generator.state = state
        return current
    g = np.random.Generator(getattr(np.random, state["bit_generator"])())
    g.bit_generator.state = state
    return g


def env_state(venv) -> tuple[dict, dict]:
    """(JSON values, arrays) of the state of the VecEnv ``venv`` (see the module docstring)."""
    values, arrays = {}, {}
    for key, (_, _, value, _) in _slots(venv).items():
        if isinstance(value, (np.ndarray, np.generic)):
            arrays[key] = np.array(value)
        elif isinstance(value, list):
            values[key] = [_generator_state(v) if isinstance(v, np.random.Generator) else v for v in value]
        elif isinstance(value, np.random.Generator):
            values[key] = _generator_state(value)
        else:
            values[key] = value
    return values, arrays


def set_env_state(venv, values: dict, arrays: dict) -> None:
    """Put the state of :func:`env_state` back into ``venv``, a VecEnv built from the same config."""
    slots = _slots(venv)
    differ = sorted(set(slots) ^ (set(values) | set(arrays)))
    if differ:
        raise ValueError(f"the saved env state does not fit this env (differs in {', '.join(differ[:3])})")
    for key, (owner, name, current, parent) in slots.items():
        if key in arrays:
            saved = arrays[key]
            if isinstance(current, np.ndarray) and current.shape == saved.shape and current.dtype == saved.dtype:
                current[...] = saved
                continue
            new = saved[()] if saved.ndim == 0 and not isinstance(current, np.ndarray) else saved.copy()
        else:
            saved = values[key]
            if isinstance(saved, dict):
                new = _generator(saved["generator"], current)
            elif isinstance(saved, list):
                old = current if isinstance(current, list) and len(current) == len(saved) else [None] * len(saved)
                new = [_generator(v["generator"], o) if isinstance(v, dict) else v for v, o in zip(saved, old)]
                if old is current:
                    current[:] = new
                    continue
            else:
                new = saved
        if _namedtuple(owner):       # e.g. a batch's field bundle, whose grids grow to one per swimmer
            holder, attr = parent if parent is not None else (None, None)
            if holder is None or _namedtuple(holder):
                raise ValueError(f"the saved env state does not fit this env ({key})")
            setattr(holder, attr, getattr(holder, attr)._replace(**{name: new}))
            continue
        setattr(owner, name, new)


# ------------------------------------------------------------------------------ checkpoints
def _flat_tensors(x) -> list:
    return [t for part in x for t in _flat_tensors(part)] if isinstance(x, tuple) else [x]


@contextlib.contextmanager
def interrupt_deferred():
    """Hold off Ctrl-C (SIGINT) until the block is done, then raise it as KeyboardInterrupt: a
    KeyboardInterrupt inside torch's zip writer left it raising RuntimeError ("unexpected pos")
    instead, so an interrupted training exited 1 with a traceback, not 130 with one line. Outside
    the main thread (no signal handlers there) the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt


def save_checkpoint(model, path: Path, info: dict) -> None:
    """Write checkpoint ``path`` of ``model`` (SB3 zip + the resume state), atomically: to a
    temporary file renamed when complete, with Ctrl-C held off until then (:func:`interrupt_deferred`).
    ``info``: the trainer's own counters (JSON)."""
    with interrupt_deferred():
        _save_checkpoint(model, path, info)


def _save_checkpoint(model, path: Path, info: dict) -> None:
    import torch

    tmp = path.with_name("saving.zip")
    model.save(str(tmp))
    name, keys, pos, has_gauss, cached = np.random.get_state()
    env_values, env_arrays = env_state(model.get_env())
    state = {"format": FORMAT, "info": info, "env": env_values,
             "model": {"num_timesteps": int(model.num_timesteps), "_n_updates": int(model._n_updates),
                       "_episode_num": int(model._episode_num)},
             "python_random": random.getstate(), "numpy_random": [name, int(pos), int(has_gauss), float(cached)]}
    arrays = {"numpy_random_keys": keys, "torch_rng": torch.get_rng_state().numpy(),
              "last_obs": model._last_obs, "last_episode_starts": model._last_episode_starts}
    lstm = getattr(model, "_last_lstm_states", None)         # sb3-contrib's RecurrentPPO
    if lstm is not None:
        arrays.update({f"lstm.{i}": t.cpu().numpy() for i, t in enumerate(_flat_tensors(lstm))})
    arrays.update({f"env.{k}": v for k, v in env_arrays.items()})
    space = getattr(model.action_space, "_np_random", None)  # SAC's random actions before learning_starts
    if space is not None:
        state["action_space_random"] = space.bit_generator.state
    replay = getattr(model, "replay_buffer", None)            # an off-policy algorithm (SAC)
    if replay is not None:
        state["replay"] = {"pos": int(replay.pos), "full": bool(replay.full)}
        arrays.update({f"replay.{k}": getattr(replay, k) for k in REPLAY_ARRAYS if getattr(replay, k, None) is not None})
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    with zipfile.ZipFile(tmp, "a") as zf:
        zf.writestr(STATE_JSON, json.dumps(state))
        zf.writestr(STATE_ARRAYS, buf.getvalue())
    os.replace(tmp, path)


def read_checkpoint(path: Path, device: str = "cpu") -> dict:
    """Everything a resume needs from checkpoint ``path``, read without unpickling (``state``,
    ``arrays``, ``tensors``); raises if the file is damaged or not a checkpoint of this format."""
    from viscogym.utils import files

    with files.open_zip(path, "checkpoint") as zf:
        for name, limit in ((STATE_JSON, STATE_JSON_LIMIT), (STATE_ARRAYS, STATE_ARRAYS_LIMIT)):
            size = zf.getinfo(name).file_size          # what it unpacks to, before it is unpacked
            if size > limit:
                raise ValueError(f"{name} unpacks to {size:,} bytes; allowed: at most {limit:,}")
        state = json.loads(zf.read(STATE_JSON))
        with np.load(io.BytesIO(zf.read(STATE_ARRAYS)), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        names = tuple(n[:-4] for n in zf.namelist() if n.endswith(".pth"))
    if state.get("format") != FORMAT:
        raise ValueError(f"checkpoint format {state.get('format')!r}, expected {FORMAT}")
    tensors = read_tensors(path, names, device)
    return {"state": state, "arrays": arrays, "tensors": tensors}


def restore(model, ckpt: dict) -> None:
    """Put checkpoint ``ckpt`` (:func:`read_checkpoint`) into ``model``, a new model of the same
    config on a new env of it (:func:`build_model`): weights, optimizer, counters, env, generators."""
    import torch

    state, arrays, tensors = ckpt["state"], ckpt["arrays"], ckpt["tensors"]
    dicts, variables = model._get_torch_save_params()   # PPO: policy, policy.optimizer; SAC: + actor/critic optimizers
    missing = [n for n in dicts if n not in tensors] + (["pytorch_variables"] if variables and
                                                         "pytorch_variables" not in tensors else [])
    if missing:
        raise ValueError(f"the checkpoint lacks {', '.join(missing)}")
    for name in dicts:
        operator.attrgetter(name)(model).load_state_dict(tensors[name])
    with torch.no_grad():
        for name in variables:               # e.g. SAC's log_ent_coef, a parameter of its own optimizer
            operator.attrgetter(name)(model).data.copy_(tensors["pytorch_variables"][name])
    if "action_space_random" in state:
        model.action_space.np_random.bit_generator.state = state["action_space_random"]
    replay = getattr(model, "replay_buffer", None)
    if replay is not None:
        for k in REPLAY_ARRAYS:
            if getattr(replay, k, None) is not None:
                getattr(replay, k)[...] = arrays[f"replay.{k}"]
        replay.pos, replay.full = int(state["replay"]["pos"]), bool(state["replay"]["full"])
    for key, value in state["model"].items():
        setattr(model, key, value)
    model._last_obs = arrays["last_obs"].copy()
    model._last_episode_starts = arrays["last_episode_starts"].copy()
    lstm = getattr(model, "_last_lstm_states", None)
    if lstm is not None:
        for i, t in enumerate(_flat_tensors(lstm)):
            t.copy_(torch.from_numpy(arrays[f"lstm.{i}"]))
    venv = model.get_env()
    expected = (venv.num_envs, *venv.observation_space.shape)
    if model._last_obs.shape != expected:
        raise ValueError(f"last observations of shape {model._last_obs.shape}, expected {expected}")
    check_finite_weights(model.policy, "checkpoint")
    set_env_state(venv, state["env"], {k[4:]: v for k, v in arrays.items() if k.startswith("env.")})
    version, internal, gauss = state["python_random"]
    random.setstate((version, tuple(internal), gauss))
    name, pos, has_gauss, cached = state["numpy_random"]
    np.random.set_state((name, arrays["numpy_random_keys"], pos, has_gauss, cached))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"].copy()))
