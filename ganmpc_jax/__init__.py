"""ganmpc-jax: GAN-MPC (Burnwal et al., 2023) as pure, jit-compiled JAX functions.

Sub-packages:
  ganmpc_jax.envs   MJX versions of DM Control cartpole-balance, pendulum-swingup, cheetah-run.
  ganmpc_jax.mpc    a batched, differentiable, control-limited iLQR (imports only jax and numpy).
"""

__version__ = "0.1.0"
