"""What a "heavier torso" is under the authors' code's reading of a variant, measured with dm_control.

`../shared/notes/authors-implementation.md` (facts from reading and running the authors' code): a
variant multiplies compiled-model fields by a factor passed through `int()` and never recomputes
MuJoCo's derived constants. This script builds, with dm_control's own cheetah, for each of the
paper's torso multipliers:

- ours: torso `body_mass` and `body_inertia` x M, then `mj_setConst` (what `ganmpc_jax.envs` does);
- theirs: torso `body_mass` x int(M), no `mj_setConst` (so `body_subtreemass` stays the demonstrator's).

and reads, on the demonstrations' states (qpos, qvel of `ganmpc_jax/data/cheetah.npz`, every 10th
step of all 50 episodes), the task's speed (`torso_subtreelinvel` x, what cheetah-run's reward reads)
and the reward `tolerance(speed, bounds=(10, inf), margin=10, linear)`. A state is not a dynamics
claim: the same (qpos, qvel) in each body, to compare what the two readings report for one motion.

    python bench_notes/session36/authors_torso.py
"""

import numpy as np
from dm_control.suite import cheetah
from dm_control.utils import rewards

demos = np.load("ganmpc_jax/data/cheetah.npz")
qpos = demos["qpos"][:, ::10].reshape(-1, 9)
qvel = demos["qvel"][:, ::10].reshape(-1, 9)


def physics(mass: float, inertia: float, set_const: bool):
    p = cheetah.Physics.from_xml_string(*cheetah.get_model_and_assets())
    p.named.model.body_mass["torso"] *= mass
    p.named.model.body_inertia["torso"] *= inertia
    if set_const:
        import mujoco
        mujoco.mj_setConst(p.model.ptr, p.data.ptr)
    return p


def speeds(p) -> np.ndarray:
    out = np.empty(len(qpos))
    for i, (q, v) in enumerate(zip(qpos, qvel)):
        with p.reset_context():
            p.data.qpos[:] = q
            p.data.qvel[:] = v
        out[i] = p.speed()
    return out


def reward(s):
    return rewards.tolerance(s, bounds=(10.0, float("inf")), margin=10.0, value_at_margin=0, sigmoid="linear")


base = cheetah.Physics.from_xml_string(*cheetah.get_model_and_assets())
print(f"cheetah: total mass {base.named.model.body_subtreemass['torso']:.3f} kg, "
      f"torso {base.named.model.body_mass['torso']:.3f} kg; {len(qpos)} demonstration states")
print("| paper's M | ours: torso x M, mj_setConst | theirs: torso mass x int(M), constants kept |"
      " theirs' speed / the true speed of its body (median) | mean reward, ours / theirs, at the demonstrator's"
      " states | at the states slower than 5 m/s (a crawl) |")
print("|---|---|---|---|---|---|")
for m in (1.0, 1.25, 1.5, 2.0):
    ours = physics(m, m, True)
    k = float(int(m))
    theirs = physics(k, 1.0, False)
    true_theirs = physics(k, 1.0, True)  # the body theirs simulates, read with its own constants
    s_ours, s_theirs, s_true = speeds(ours), speeds(theirs), speeds(true_theirs)
    moving = np.abs(s_true) > 0.1
    ratio = np.median(s_theirs[moving] / s_true[moving])
    slow = np.abs(s_ours) < 5.0
    print(f"| {m:g} | torso {ours.named.model.body_mass['torso']:.2f} kg, total "
          f"{ours.named.model.body_subtreemass['torso']:.2f} | torso {theirs.named.model.body_mass['torso']:.2f} kg, "
          f"total read as {theirs.named.model.body_subtreemass['torso']:.2f} | {ratio:.3f} | "
          f"{reward(s_ours).mean():.3f} / {reward(s_theirs).mean():.3f} | "
          f"{reward(s_ours[slow]).mean():.3f} / {reward(s_theirs[slow]).mean():.3f} (n = {slow.sum()}) |")
