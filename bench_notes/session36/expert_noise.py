"""How close to the demonstrator must a cheetah imitator act to keep running? (issue 11, session 36)

The shipped demonstrator's policy, acting as when it recorded the demonstrations, with Gaussian noise
of std ``sigma`` added to each action (clipped to [-1, 1]), in dm_control's cheetah-run (real
episodes of 1000 steps, the task's reward and random initial states), in three of our bodies: the
demonstrator's (M1 F1 B1), torso x1.5 (M1.5 F1 B1) and the broken front ankle (M1 F0 B1: the ffoot
joint's spring removed, its motor kept), each built as ``ganmpc_jax.envs`` builds it (the edit, then
``mj_setConst``). Relative reward = mean return / the demonstrations' mean return (803.8); "ran" =
episodes above 600; "flipped" = the share of
control steps with the torso pitched past vertical (cos rooty < 0: on its back or head).

    python bench_notes/session36/expert_noise.py --episodes 10
"""

import argparse

import jax
import mujoco
import numpy as np
from dm_control import suite

from ganmpc_jax import demos, experts

p = argparse.ArgumentParser()
p.add_argument("--episodes", type=int, default=10)
p.add_argument("--seed", type=int, default=300)
args = p.parse_args()
expert = experts.load(experts.shipped_path("cheetah"))
policy = jax.jit(expert.policy())
repeat = int(expert.config["action_repeat"])
denominator = float(demos.load("cheetah").rewards.sum(axis=1).mean())
BODIES = {"M1 F1 B1": (1.0, False), "M1.5 F1 B1": (1.5, False), "M1 F0 B1": (1.0, True)}


def episode(torso: float, front_broken: bool, sigma: float, seed: int) -> tuple[float, float]:
    env = suite.load("cheetah", "run", task_kwargs={"random": seed})
    ph = env.physics
    ph.named.model.body_mass["torso"] *= torso
    ph.named.model.body_inertia["torso"] *= torso
    if front_broken:
        ph.named.model.jnt_stiffness["ffoot"] = 0.0
    mujoco.mj_setConst(ph.model.ptr, ph.data.ptr)
    rng = np.random.default_rng(seed)
    ts, total, flipped, steps = env.reset(), 0.0, 0, 0
    while not ts.last():
        obs = np.concatenate([ts.observation["position"], ts.observation["velocity"]])
        a = np.clip(np.asarray(policy(obs)) + sigma * rng.standard_normal(6), -1.0, 1.0)
        for _ in range(repeat):
            ts = env.step(a)
            total += ts.reward
            flipped += np.cos(ph.named.data.qpos["rooty"][0]) < 0  # torso pitched past vertical
            steps += 1
            if ts.last():
                break
    return total, flipped / steps


print(f"demonstrations' mean return {denominator:.1f}; {args.episodes} episodes a point, seeds {args.seed}-")
sigmas = (0.0, 0.1, 0.2, 0.4, 0.8)
print("| body | " + " | ".join(f"sigma {s:g}" for s in sigmas) + " |")
print("|---|" + "---|" * len(sigmas))
for name, (torso, front) in BODIES.items():
    cells = []
    for s in sigmas:
        r, f = np.array([episode(torso, front, s, args.seed + e) for e in range(args.episodes)]).T
        cells.append(f"{r.mean() / denominator:.3f} (ran {(r > 600).sum()}/{len(r)}; flipped {f.mean():.0%})")
    print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
