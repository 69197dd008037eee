"""Safe save and load of a trained navigation DQN: ``model.pt`` (weights) and ``policy.json`` (what they are).

``policy.json`` holds ``decision`` ("routing"), ``policy`` ("dqn"), ``version``,
``args`` (the training :class:`~learning.dqn.Args`), ``network`` (its sizes) and
``observation`` (shape, map size, mode, start, goal and a hash of the free
grid). Loading reads the weights with ``torch.load(weights_only=True)`` (no
code runs from the file) and checks both files against each other and, when
given, against the environment; any mismatch is an
:class:`~warehouse_ops.errors.InputError` naming the file (exit 2).
"""
from __future__ import annotations

import hashlib
from dataclasses import asdict
from pathlib import Path

import torch

from warehouse_ops import __version__
from warehouse_ops.errors import InputError, read_json_object
from warehouse_ops.outputs import write_json

from .dqn import Args, QNetwork
from .envs import NavEnv

MODEL, META = "model.pt", "policy.json"
SPEC_KEYS = ("shape", "height", "width", "mode", "layout_hash")  # must match the env's to use a policy there


def layout_hash(free) -> str:
    """SHA-256 of the free grid (rows of ``.``/``#``): the map a navigation policy was trained on."""
    text = "\n".join("".join("." if f else "#" for f in row) for row in free)
    return hashlib.sha256(text.encode()).hexdigest()


def observation_spec(env: NavEnv) -> dict:
    """What a policy's input means: shape, map size, mode, start, goal, layout hash."""
    return {"shape": list(env.observation_space.shape), "height": env.layout.height, "width": env.layout.width,
            "mode": env.mode, "start": list(env.start), "goal": list(env.goal),
            "layout_hash": layout_hash(env.layout.free)}


def save_checkpoint(folder: str | Path, model: QNetwork, args: Args, env: NavEnv) -> None:
    """Write ``model.pt`` and ``policy.json`` into *folder*."""
    folder = Path(folder)
    torch.save(model.state_dict(), folder / MODEL)
    first, last = model.net[0], model.net[-1]
    write_json(folder / META, {
        "decision": "routing", "policy": "dqn", "version": __version__, "args": asdict(args),
        "network": {"n_obs": first.in_features, "n_actions": last.out_features, "hidden": first.out_features},
        "observation": observation_spec(env),
    })


def read_meta(folder: str | Path) -> dict:
    """``policy.json`` of a DQN checkpoint, checked for the keys loading needs."""
    path = Path(folder) / META
    meta = read_json_object(path, f"a DQN policy folder holds {MODEL} and {META}; "
                                  f"train one with 'warehouse-ops train nav'")
    if meta.get("policy") != "dqn":
        raise InputError(f"{path}: key policy: expected 'dqn', got {meta.get('policy')!r}")
    for key, sub in (("network", ("n_obs", "n_actions", "hidden")), ("observation", SPEC_KEYS)):
        part = meta.get(key)
        missing = [k for k in sub if not isinstance(part, dict) or k not in part]
        if missing:
            raise InputError(f"{path}: key {key}: missing {', '.join(missing)}")
    net, obs = meta["network"], meta["observation"]
    if not all(type(net[k]) is int and net[k] > 0 for k in ("n_obs", "n_actions", "hidden")):
        raise InputError(f"{path}: key network: n_obs, n_actions and hidden must be positive integers")
    if obs["shape"] != [net["n_obs"]]:
        raise InputError(f"{path}: key observation.shape: {obs['shape']!r} does not match network.n_obs "
                         f"{net['n_obs']}")
    return meta


def check_spec(meta: dict, env: NavEnv, path: Path) -> None:
    """The checkpoint's observation spec must match *env*'s."""
    want = observation_spec(env)
    for key in SPEC_KEYS:
        got = meta["observation"][key]
        if got != want[key]:
            what = "the policy was trained on another map" if key == "layout_hash" else f"got {got!r}"
            raise InputError(f"{path}: key observation.{key}: the environment needs {want[key]!r}, {what}")


def load_checkpoint(folder: str | Path, env: NavEnv | None = None) -> tuple[QNetwork, dict]:
    """The Q-network of a checkpoint folder (in eval mode) and its ``policy.json``.

    With *env*, the observation spec must match it (shape, map size, mode, map).
    """
    folder = Path(folder)
    meta = read_meta(folder)
    if env is not None:
        check_spec(meta, env, folder / META)
    path = folder / MODEL
    if not path.is_file():
        raise InputError(f"{path}: missing (the weights of the policy in {folder / META})")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many kinds (pickle, zip, runtime) on a bad file
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise InputError(f"{path}: not a readable PyTorch checkpoint ({reason[:200]})") from None
    net = meta["network"]
    model = QNetwork(net["n_obs"], net["n_actions"], net["hidden"])
    try:
        model.load_state_dict(state)
    except (RuntimeError, TypeError, KeyError, AttributeError) as err:
        reason = str(err).strip().splitlines()[0]
        raise InputError(f"{path}: the weights do not fit the network in {META} ({reason[:200]})") from None
    return model.eval(), meta
