"""ganmpc-jax: GAN-MPC (Burnwal et al., 2023) as pure, jit-compiled JAX functions.

Sub-packages and modules:
  ganmpc_jax.envs     MJX versions of DM Control cartpole-balance, pendulum-swingup, cheetah-run.
  ganmpc_jax.mpc      a batched, differentiable, control-limited iLQR (imports only jax and numpy).
  ganmpc_jax.models   dynamics, BC policy, next-state predictor, MPC cost, LSTM discriminator.
  ganmpc_jax.train    Algorithm 1: ``init_state``, ``train_step``, ``train``.
  ganmpc_jax.demos    the demonstration format and loader.
  ganmpc_jax.compare  sweeps against a base sweep, seed for seed, by the project's adoption rule (JSON only).

The most used names are importable from the top (loaded on first use, so ``import ganmpc_jax``
stays cheap): ``load_policy``, ``train``, ``train_step``, ``init_state``, ``make_models``,
``TrainConfig``, ``HParams``, ``resolve_config``.
"""

__version__ = "0.1.0"

_LAZY = {
    "load_policy": ("ganmpc_jax.runs", "load_policy"),
    "train": ("ganmpc_jax.train", "train"),
    "train_step": ("ganmpc_jax.train", "train_step"),
    "init_state": ("ganmpc_jax.train", "init_state"),
    "make_models": ("ganmpc_jax.agent", "make_models"),
    "TrainConfig": ("ganmpc_jax.config", "TrainConfig"),
    "HParams": ("ganmpc_jax.config", "HParams"),
    "resolve_config": ("ganmpc_jax.config", "resolve"),
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'ganmpc_jax' has no attribute {name!r}")
