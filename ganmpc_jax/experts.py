"""Demonstrators: brax SAC (or PPO) on our MJX envs with default physics, saved with orbax.

The paper's demonstrators are SAC agents. brax is called through :mod:`ganmpc_jax.brax_compat` (a
jax-0.10 shim and full-reset training episodes); demonstrations are recorded with
:mod:`ganmpc_jax.recording`.

An action repeat ``r`` means the policy picks an action every ``r`` control steps and holds it; the
recorded demonstrations hold every control step (``metadata['action_repeat']`` says ``r``).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import json
import pathlib
import time
from typing import Any, Callable, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from ganmpc_jax import envs, settings
from ganmpc_jax.brax_compat import brax_compat, full_reset_wrap

# Per-task training settings: ``configs/<task>.json``'s ``expert`` (its ``why`` says how each was found).
EXPERT_SETTINGS: dict[str, dict[str, Any]] = {task: settings.expert_settings(task) for task in settings.TASKS}


class _TimeLimit(Exception):
    """Raised from the progress callback to stop brax's training loop at ``time_limit``."""


@dataclasses.dataclass(frozen=True)
class Expert:
    """A trained demonstrator: brax policy parameters and what is needed to rebuild the network."""

    task: str
    params: Any  # (normalizer_params, policy_params) as brax returns them
    config: dict

    def policy(self) -> Callable[[jax.Array], jax.Array]:
        """Deterministic policy ``obs (..., obs_dim) -> action (..., act_dim)``, jit-able."""
        return _make_policy(self.config, self.params)


def _networks(config: Mapping[str, Any]):
    from brax.training.acme import running_statistics
    from brax.training.agents.ppo import networks as ppo_networks
    from brax.training.agents.sac import networks as sac_networks

    pre = running_statistics.normalize if config["normalize_observations"] else (lambda x, y: x)
    if config["algo"] == "sac":
        nets = sac_networks.make_sac_networks(config["observation_size"], config["action_size"],
                                              preprocess_observations_fn=pre,
                                              hidden_layer_sizes=tuple(config["hidden"]))
        return nets, sac_networks.make_inference_fn(nets)
    nets = ppo_networks.make_ppo_networks(config["observation_size"], config["action_size"],
                                          preprocess_observations_fn=pre,
                                          policy_hidden_layer_sizes=tuple(config["hidden"]))
    return nets, ppo_networks.make_inference_fn(nets)


def _make_policy(config, params):
    _, make_inference = _networks(config)
    policy = make_inference(params, deterministic=True)

    def act(obs):
        action, _ = policy(obs, jax.random.PRNGKey(0))
        return jnp.clip(action, -1.0, 1.0)

    return act


def train(task: str, *, seed: int = 0, progress_fn: Callable[[int, dict], None] | None = None,
          num_evals: int = 5, time_limit: float | None = None, checkpoint_dir: str | pathlib.Path | None = None,
          **overrides) -> tuple[Expert, dict]:
    """Trains a demonstrator on ``envs.make(task)`` (default physics) and returns its best policy.

    For SAC, brax saves the policy at every evaluation (``checkpoint_dir``, a temporary folder by
    default) and evaluates the DETERMINISTIC policy (the one demonstrations are recorded with; brax's
    stochastic evaluation ranks checkpoints differently). The returned expert is the checkpoint with
    the best evaluation, also when ``time_limit`` stops training early.

    Args:
      task: one of ``envs.TASKS``.
      seed: training seed.
      progress_fn: called as ``progress_fn(env_steps, metrics)`` at each evaluation; ``metrics``
        holds ``eval/episode_reward``, ``best_return``, ``best_step`` and ``elapsed_s``.
      num_evals: evaluations during training (each saves a checkpoint).
      time_limit: seconds; training stops at the first evaluation after it (once one checkpoint
        exists) and keeps the best so far.
      checkpoint_dir: where brax's per-evaluation checkpoints go (kept); default a temporary folder.
      **overrides: entries of ``EXPERT_SETTINGS[task]`` to replace.

    Returns:
      ``(expert, info)`` where ``info`` holds the training wall time, env steps reached, the best
      evaluation (``best_return``, ``best_step``), ``stopped_early`` and the last evaluation.
    """
    import tempfile

    if task not in EXPERT_SETTINGS:
        raise ValueError(f"task must be one of {sorted(EXPERT_SETTINGS)}, got {task!r}")
    unknown = set(overrides) - set(EXPERT_SETTINGS[task])
    if unknown:
        raise ValueError(f"unknown expert setting(s) {sorted(unknown)}; allowed: {sorted(EXPERT_SETTINGS[task])}")
    if time_limit is not None and not (time_limit > 0):
        raise ValueError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    s = {**EXPERT_SETTINGS[task], **overrides}
    env = envs.make(task)
    progress = progress_fn or (lambda *_: None)
    ckpt_dir = pathlib.Path(checkpoint_dir or tempfile.mkdtemp(prefix=f"ganmpc-expert-{task}-")).absolute()
    last: dict = {}
    best = {"return": -np.inf, "step": None}
    t0 = time.time()

    def _progress(step, metrics):
        last.update({k: float(v) for k, v in metrics.items() if np.ndim(v) == 0})
        ret = last.get("eval/episode_reward", -np.inf)
        # brax saves the checkpoint of a step just before evaluating it (none for the initial policy).
        if ret > best["return"] and (ckpt_dir / f"{int(step):012d}").is_dir():
            best.update({"return": ret, "step": int(step)})
        last.update(best_return=float(best["return"]), best_step=best["step"] or 0, elapsed_s=time.time() - t0)
        progress(int(step), last)
        if time_limit is not None and time.time() - t0 > time_limit and best["step"] is not None:
            raise _TimeLimit  # only once a checkpoint exists to keep

    common = dict(environment=env, num_timesteps=int(s["num_timesteps"]), episode_length=env.episode_length,
                  action_repeat=int(s["action_repeat"]), num_envs=int(s["num_envs"]),
                  num_eval_envs=16, learning_rate=float(s["learning_rate"]),
                  discounting=float(s["discounting"]), seed=seed, batch_size=int(s["batch_size"]),
                  num_evals=num_evals, normalize_observations=True, progress_fn=_progress,
                  wrap_env_fn=full_reset_wrap)
    stopped = False
    with brax_compat():
        if s["algo"] == "sac":
            from brax.training.agents.sac import checkpoint as sac_checkpoint
            from brax.training.agents.sac import networks as sac_networks
            from brax.training.agents.sac import train as sac

            factory = functools.partial(sac_networks.make_sac_networks, hidden_layer_sizes=tuple(s["hidden"]),
                                        q_network_layer_norm=bool(s.get("q_layer_norm", False)))
            try:
                _, params, _ = sac.train(**common, grad_updates_per_step=int(s["grad_updates_per_step"]),
                                         # A buffer that never fills: brax's SAC copies a full buffer on insert.
                                         max_replay_size=int(s["num_timesteps"]) // int(s["action_repeat"]),
                                         min_replay_size=min(8192, int(s["num_timesteps"]) // 10),
                                         network_factory=factory, deterministic_eval=True,
                                         checkpoint_logdir=str(ckpt_dir))
            except _TimeLimit:
                stopped, params = True, None
            if best["step"] is not None:
                params = tuple(sac_checkpoint.load(ckpt_dir / f"{best['step']:012d}"))
            elif params is None:
                raise RuntimeError(f"time_limit={time_limit}s passed before the first evaluation: no policy kept")
        elif s["algo"] == "ppo":
            from brax.training.agents.ppo import networks as ppo_networks
            from brax.training.agents.ppo import train as ppo

            factory = functools.partial(ppo_networks.make_ppo_networks,
                                        policy_hidden_layer_sizes=tuple(s["hidden"]))
            try:
                _, params, _ = ppo.train(**common, network_factory=factory, unroll_length=20,
                                         num_minibatches=32, num_updates_per_batch=4, entropy_cost=1e-2)
            except _TimeLimit:
                raise RuntimeError("time_limit is supported for SAC only (PPO keeps no checkpoints here)") from None
        else:
            raise ValueError(f"algo must be 'sac' or 'ppo', got {s['algo']!r}")
    wall = time.time() - t0
    params = jax.tree.map(np.asarray, tuple(params))
    steps = int(best["step"]) if best["step"] is not None else int(s["num_timesteps"])
    config = dict(task=task, algo=s["algo"], hidden=list(s["hidden"]), normalize_observations=True,
                  observation_size=env.observation_size, action_size=env.action_size,
                  action_repeat=int(s["action_repeat"]), seed=seed, training_steps=steps,
                  settings={k: (list(v) if isinstance(v, tuple) else v) for k, v in s.items()},
                  train_wall_s=wall, device=str(jax.devices()[0].device_kind), jax=jax.__version__)
    info = dict(wall_s=wall, env_steps=steps, last_eval=last, best_return=float(best["return"]),
                best_step=best["step"], stopped_early=stopped, checkpoint_dir=str(ckpt_dir))
    return Expert(task, params, config), info


SHIPPED_DIR = pathlib.Path(str(importlib.resources.files("ganmpc_jax.data"))) / "experts"


def shipped_path(task: str) -> pathlib.Path:
    """The folder of the demonstrator shipped for ``task`` (it may not exist for every task)."""
    return SHIPPED_DIR / task


def save(directory: str | pathlib.Path, expert: Expert) -> pathlib.Path:
    """Saves ``expert`` as an orbax checkpoint ``params/`` plus ``expert.json`` in ``directory``."""
    import orbax.checkpoint as ocp

    directory = pathlib.Path(directory).absolute()
    directory.mkdir(parents=True, exist_ok=True)
    ckpt = ocp.StandardCheckpointer()
    target = directory / "params"
    ckpt.save(target, expert.params, force=True)
    ckpt.wait_until_finished()
    (directory / "expert.json").write_text(json.dumps(expert.config, indent=1, sort_keys=True))
    return directory


def load(directory: str | pathlib.Path) -> Expert:
    """Loads an expert saved by :func:`save`; clear errors for a missing or corrupt folder."""
    import orbax.checkpoint as ocp

    directory = pathlib.Path(directory).absolute()
    meta = directory / "expert.json"
    if not meta.is_file():
        raise FileNotFoundError(f"no expert at {directory}: expected {meta}")
    config = json.loads(meta.read_text())
    nets, _ = _networks(config)
    # Abstract structure from a fresh init, so orbax restores the exact pytree types.
    from brax.training.acme import running_statistics
    from brax.training.acme import specs

    norm = running_statistics.init_state(specs.Array((config["observation_size"],), jnp.dtype("float32")))
    policy = nets.policy_network.init(jax.random.PRNGKey(0))
    abstract = jax.tree.map(ocp.utils.to_shape_dtype_struct, (norm, policy))
    try:
        params = ocp.StandardCheckpointer().restore(directory / "params", abstract)
    except Exception as e:
        raise ValueError(f"corrupt expert checkpoint at {directory / 'params'}: {e}") from None
    return Expert(config["task"], params, config)
