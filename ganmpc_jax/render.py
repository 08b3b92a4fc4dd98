"""An MP4 of a trained imitator beside the demonstrator, with MuJoCo's offscreen renderer.

The imitator's episode runs in the MJX env of its own physics (the run's policy, jitted); the
demonstrator's is one recorded demonstration (``qpos`` replayed, default physics). Both are drawn
with ``mujoco.Renderer`` on the host (``MUJOCO_GL=egl``: a GPU's EGL, or Mesa's software EGL on a
CPU; ``osmesa`` also works where installed) and written side by side with ``imageio``
(ffmpeg). Needs the optional extra ``ganmpc-jax[render]``.
"""

from __future__ import annotations

import os
import pathlib

import numpy as np

__all__ = ["render_run"]


def _frames(mj_model, qpos, width, height, camera):
    import mujoco

    data = mujoco.MjData(mj_model)
    out = []
    with mujoco.Renderer(mj_model, height, width) as renderer:
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_forward(mj_model, data)
            renderer.update_scene(data, camera=camera)
            out.append(renderer.render().copy())
    return out


def render_run(run_dir, out: str | os.PathLike, *, steps: int = 500, seed: int = 0, width: int = 320,
               height: int = 240, fps: int | None = None, camera: int | str = 0) -> dict:
    """Writes ``out`` (.mp4): the run's policy (left) and a demonstration (right), ``steps`` steps.

    MuJoCo picks its OpenGL platform when first imported: in a process that imported it before
    calling this, set ``MUJOCO_GL=egl`` (or ``osmesa``) in the environment beforehand.

    Returns:
      ``{"path", "frames", "imitator_return", "demonstrator_return"}`` over the rendered steps.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import imageio.v2 as imageio
    except ImportError as e:
        raise ImportError(f"rendering needs the optional extra: pip install \"ganmpc-jax[render]\" ({e})") from None
    import jax
    import jax.numpy as jnp

    from ganmpc_jax import demos as demos_lib
    from ganmpc_jax.envs import get_task
    from ganmpc_jax.agent import make_receding_actor
    from ganmpc_jax.envs import base as env_base
    from ganmpc_jax.runs import load_state, physics_of
    from ganmpc_jax.train import policy_of

    resolved, models, hparams, physics_params, _, _, state = load_state(run_dir)
    (init, act), policy = make_receding_actor(models), policy_of(state, hparams)
    env = models.env
    steps = min(int(steps), env.episode_length)

    @jax.jit
    def episode(key):
        s0 = env.reset(key, physics=physics_params)

        def step(c, _):
            s, carry = c
            carry, action = act(policy, carry, s.obs)
            nxt = env.step(s, action, physics=physics_params)
            return (nxt, carry), (nxt.pipeline_state.qpos, nxt.reward)

        _, (qpos, rewards) = jax.lax.scan(step, (s0, init()), None, length=steps)
        return jnp.concatenate([s0.pipeline_state.qpos[None], qpos]), rewards

    qpos, rewards = (np.asarray(x) for x in episode(jax.random.PRNGKey(seed)))
    task = get_task(models.config.task)
    physics = physics_of(resolved, pathlib.Path(run_dir) / "config.json")  # as trained, if renamed since
    imitator_model = env_base.edit_model(task, env_base.load_model(task.xml), **physics)
    demo_model = env_base.load_model(task.xml)
    d = demos_lib.load(models.config.task, resolved.get("demos"))
    left = _frames(imitator_model, qpos, width, height, camera)
    right = _frames(demo_model, d.qpos[0, : steps + 1], width, height, camera)
    fps = fps or int(round(1.0 / env.dt))
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(out, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
        for a, b in zip(left, right):
            writer.append_data(np.concatenate([a, np.full((height, 4, 3), 255, np.uint8), b], axis=1))
    return dict(path=str(out), frames=len(left), imitator_return=float(rewards.sum()),
                demonstrator_return=float(d.rewards[0, :steps].sum()))
