"""Run settings without JAX: static shapes and loop lengths (:class:`TrainConfig`), the traced
hyperparameters' names, defaults and meaning (:class:`HParamsSpec`; the pytree itself is
:class:`ganmpc_jax.config.HParams`), the paper's per-task defaults (``configs/*.json``) and presets.

Pure Python, so that the CLI can build its parser (``--help``, argument errors) without importing
JAX. Everything here is re-exported by :mod:`ganmpc_jax.config`.

``TrainConfig`` is hashable and static under ``jit``: changing it recompiles. ``HParams`` is a pytree
of scalars passed as a traced argument, so ``jax.vmap(train, in_axes=(0, None, 0, None))`` sweeps
learning rates or loss weights in one compile.

Values the paper's hyperparameter table (Table A.4) gives are marked "paper"; every other default
is our choice, explained beside it and in BENCHMARKS.md.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import json
import math
import numbers
from typing import Any, Mapping


ALGOS = ("gan-mpc", "l2-mpc-sa", "l2-mpc-s", "bc")
TASKS = ("cartpole", "pendulum", "cheetah")  # the one list: envs' registry and the CLI read it

# The allowed values of every string setting of TrainConfig (None: the setting may be unset); read by
# TrainConfig's checks and the CLI's ``choices``.
CHOICES: dict[str, tuple[Any, ...]] = {
    "activation": ("relu", "swish", "tanh"),
    "state_mask": (None, "partial"),
    "action_ref": ("guess", "zero"),
    "gen_rollout": ("plan", "receding"),
    "gen_start": ("demo", "replay"),
    "gen_windows": ("fixed", "fresh"),
    "disc_input": ("absolute", "relative"),
    "gen_objective": ("paper", "non_saturating"),
    "stage_cost": ("track", "flow"),
    "track_target": ("next_state", "nearest_demo"),
    "mpc_guess": ("bc", "warm"),
    "ilqr_line_search": ("parallel", "backtracking", "auto"),
    "episode_batching": ("vmap", "map"),
}


# Float settings with their own range checks (name, test, what is allowed), kept out of the integer check.
_FLOAT_CHECKS = (("terminal_value", lambda v: v >= 0.0, ">= 0"),
                 ("value_discount", lambda v: 0.0 < v < 1.0, "in (0, 1)"),
                 ("value_bandwidth", lambda v: v > 0.0, "> 0"))
# What each float static setting allows, as the CLI's help says it (checked in TrainConfig.validate).
FLOAT_ALLOWED = {"cost_init_scale": "in (0, 1]", "ilqr_cost_tol": "in (0, 1]",
                 **{name: allowed for name, _, allowed in _FLOAT_CHECKS}}


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Static settings of one run (shapes, loop lengths, widths).

    Attributes:
      task: ``cartpole`` | ``pendulum`` | ``cheetah``.
      algo: ``gan-mpc`` | ``l2-mpc-sa`` | ``l2-mpc-s`` | ``bc``.
      num_demos: demonstrations used (paper: 50).
      traj_len: steps kept of each demonstration and of each imitator rollout (paper: 500).
      n_pre: dynamics pre-training epochs on demonstrator transitions (paper: 2).
      k_rollouts: imitator rollouts in the real env per iteration (paper: K = 1).
      n_dyn: dynamics fine-tuning epochs per iteration (paper: 2, cheetah 5; cartpole ours: 20, its
        configs file's ``ours``: with 2 the closed loop swings from one iteration to the next).
      dyn_ensemble: how many dynamics networks predict together (the mean of their normalised
        deltas), each from its own initial key and fitted with its own loss on the same batches
        (:mod:`ganmpc_jax.models.dynamics`). 1, the paper's single model, is the default. Ours,
        beyond the paper, an option: on two cheetah runs' episodes 5 networks cut the model's
        10-step error on each new episode by ~15% (BENCHMARKS.md, session 44), but in closed loop
        (GAN-MPC M2 F1 B0, training seeds 100-102) the reward was level with one network's:
        0.083 against 0.081, higher at 2 of 3 seeds (session 45). The MPC then costs ~2.4x a step.
      n_mpc: training iterations (paper: 10, cheetah 20).
      horizon: MPC planning horizon H (paper: 10).
      gen_len: generator rollout length P (paper: 10).
      batch_size: discriminator batch B, B/2 real + B/2 generated (paper: 128); also the
        minibatch of the supervised fits.
      dyn_hidden / cost_hidden: MLP widths (paper: 4 x 200 and 4 x 128, ReLU).
      policy_hidden / next_state_hidden: BC policy and N_Psi widths (ours).
      disc_hidden: LSTM width of the discriminator (ours).
      activation: hidden activation of the dynamics and cost MLPs (paper: relu).
      ilqr_iterations: iLQR budget per solve (ours: 10; the authors allow up to 100).
      bc_epochs / ns_epochs: epochs of the BC and N_Psi fits (ours).
      disc_steps / gen_steps: discriminator / generator Adam steps per iteration (ours: 200 and 10;
        Algorithm 1 reads as one each, with which the discriminator stays at chance).
      eval_episodes / eval_len: final evaluation (paper: 50 rollouts of 1000 steps).
      state_mask: ``None`` or ``"partial"`` (cheetah: positions and rootx velocity only).
      cost_init_scale: output-layer initialisation of the learned terminal cost relative to
        Glorot-uniform (ours: 0.01, so the MPC starts as the engineered tracking MPC; 1.0 is the
        paper's literal Glorot start). See ``CostConfig.out_init_scale``.
      action_ref: what the engineered action penalty measures actions against: ``zero``
        (``action_weight * |u|^2``, an effort penalty) or ``guess`` (``action_weight *
        |u - u_BC|^2``, the departure from the BC initial guess at each stage; with the ``track``
        cost, 0.3 of it kept the MPC at its BC guess). Ours: ``guess``; ``zero`` with ``flow``.
      stage_cost: the engineered stage distance: ``track`` (the normalised distance of each planned
        state to N_Psi's predicted path from the current state, ``(H+1, n)`` targets) or ``flow``
        (at each planned state, the distance of the imitator's predicted next state to the one
        the demonstrator would reach from there, predicted by the pre-trained demonstrator dynamics
        under the BC action, in units of the demonstrator's per-step change: an action is cheap
        when it makes the imitator's transition look like the demonstrator's). Ours: ``track``
        by default, ``flow`` for pendulum (its ``configs`` file's ``ours``; measured there, where
        the BC-anchored ``track`` MPC stays at its BC guess: BENCHMARKS.md).
      track_target: the ``track`` cost's target path from the current state ``s``: ``next_state``
        (``N_Psi`` applied ``H`` times from ``s``: where the demonstrator would go from ``s``) or
        ``nearest_demo`` (the ``H`` demonstration states that followed the demonstrator's state
        nearest to ``s``, in the demonstrations' per-entry std units over the observed entries:
        a path back onto the demonstrator's states from wherever the imitator is; ``N_Psi``, fitted
        on demonstrator transitions only, is queried there off its data, and at the cheetah's broken
        front ankle its path from the imitator's standing states asks for -0.46 m/s: BENCHMARKS.md).
        Ours: ``next_state``; ``nearest_demo`` is an option (needs ``stage_cost="track"``).
      mpc_guess: the initial control guess of each receding-horizon solve (env rollouts, the
        evaluation, receding generator rollouts, ``load_policy``): ``bc`` (the BC policy rolled out
        in the learned model, at every step: the paper's) or ``warm`` (the previous step's plan
        shifted by one stage, its last control repeated; BC's at an episode's first step). Ours:
        ``bc``: a trained cartpole policy re-evaluated with ``warm`` and ``ilqr_cost_tol=1e-4``
        scored 0.231 against 0.372 cold (BENCHMARKS.md); ``warm`` stays an option.
      ilqr_cost_tol: iLQR's convergence test on the relative decrease of the plan's cost per
        accepted step (``None``: the solver's default, 10 float32 epsilons, which in practice
        spends the whole ``ilqr_iterations`` budget); a solve that converges stops early. Ours: None.
      ilqr_line_search: iLQR's line search (``ganmpc_jax.mpc.ilqr``'s ``line_search_mode``):
        ``parallel`` (every step size at once), ``backtracking`` (one at a time, first acceptable:
        cheaper on a CPU) or ``auto`` (backtracking on the CPU backend, parallel elsewhere). Ours:
        ``parallel``.
      episode_batching: how the evaluation's episodes share the device: ``vmap`` (one batched
        program: a converged iLQR solve then waits for the slowest of the batch) or ``map`` (one
        episode after another, each solve stopping when it converges). The same results either
        way (up to rounding), so a table cell's saved seeds do not depend on it. For a trained
        pendulum policy on a 2-core CPU, vmapped groups of 16 episodes (a mode tried at 00d2494
        and dropped) ran 0.88x as fast as one vmap of 48 (BENCHMARKS.md, "Evaluation speed"). Ours: ``vmap``.
      gen_rollout: the generator's trajectories: ``receding`` (P-1 MPC solves, each applying
        its first action: Section 4) or ``plan`` (the first P states of one solve from the
        window's first state, as the authors' code does: P-1 times cheaper; needs P <= H + 1).
      gen_start: where the generator's rollouts start: ``demo`` (the first states of the B/2
        demonstrator windows they are compared with: Algorithm 1) or ``replay`` (B/2 states drawn
        uniformly from the imitator's own real-env rollouts in the replay set, so that the
        discriminator sees the learned MPC from the states the imitator actually visits; the
        demonstrator's windows stay the real side). ``gan-mpc`` only: the L2 baselines compare
        each generated window with the demonstrator window it started from. Ours: ``demo``.
      gen_windows: the windows each of an iteration's ``gen_steps`` generator steps trains on:
        ``fixed`` (one batch of B/2 windows drawn per iteration, the discriminator's, for every
        step: Algorithm 1 read as one batch) or ``fresh`` (a new batch of B/2 demonstrator windows,
        and their starts, for each step, as the authors' code passes over many demonstrator windows
        per iteration; the discriminator keeps the iteration's batch). Meant with ``gen_steps`` well
        above 10, where one batch's 64 windows would carry every step. Ours: ``fixed``.
      disc_input: what the discriminator sees of each window: ``absolute`` (the states: the
        paper's) or ``relative`` (each state minus the window's first state, so that where a window
        starts, which the generator cannot change, cannot decide the game; meant for
        ``gen_start="replay"``). ``gan-mpc`` only. Ours: ``absolute``.
      gen_objective: the generator's loss on its windows given the discriminator's probability
        ``Q``: ``paper`` (``E log(1 - Q)``, Algorithm 1's; its gradient in a window's logit is
        ``-Q``, so where the discriminator is sure, e.g. the cheetah's M2 F1 B1, accuracy ~1.00 and
        ``Q`` ~0.001-0.01, the windows it finds least fake carry the step) or ``non_saturating``
        (``-E log Q``, gradient ``-(1 - Q)``: every window alike; Goodfellow et al.'s variant).
        Adam rescales either to steps of ~``lr``, so the two differ in direction, not step size.
        ``gan-mpc`` only. Ours: ``paper``.
      terminal_value: weight ``w`` of an engineered terminal cost ``w (1 - V(x_H))`` from the
        demonstrator-occupancy value ``V`` (:mod:`ganmpc_jax.models.value`: high where the
        demonstrator soon spends its time where it spends most of it; read from the
        demonstrations' states, no reward), added to the MPC cost of every algorithm but ``bc``.
        ``0`` (the library default) leaves it out, as the paper does. Ours, beyond the paper:
        pendulum's default is 10 (its configs file's ``ours``; BENCHMARKS.md, "A terminal cost
        that knows what lies past the horizon" and "The terminal value becomes pendulum's default").
      value_discount / value_bandwidth: that value's discount per step, in ``(0, 1)``, and its
        kernel width in normalised units, ``> 0`` (read only when ``terminal_value > 0``).
    """

    task: str = "pendulum"
    algo: str = "gan-mpc"
    num_demos: int = 50
    traj_len: int = 500
    n_pre: int = 2
    k_rollouts: int = 1
    n_dyn: int = 2
    dyn_ensemble: int = 1
    n_mpc: int = 10
    horizon: int = 10
    gen_len: int = 10
    batch_size: int = 128
    dyn_hidden: tuple[int, ...] = (200, 200, 200, 200)
    cost_hidden: tuple[int, ...] = (128, 128, 128, 128)
    policy_hidden: tuple[int, ...] = (256, 256)
    next_state_hidden: tuple[int, ...] = (200, 200)
    disc_hidden: int = 64
    activation: str = "relu"
    ilqr_iterations: int = 10
    bc_epochs: int = 20
    ns_epochs: int = 20
    disc_steps: int = 200
    gen_steps: int = 10
    eval_episodes: int = 50
    eval_len: int = 1000
    state_mask: str | None = None
    cost_init_scale: float = 0.01
    action_ref: str = "guess"
    gen_rollout: str = "plan"
    gen_start: str = "demo"
    gen_windows: str = "fixed"
    disc_input: str = "absolute"
    gen_objective: str = "paper"
    stage_cost: str = "track"
    track_target: str = "next_state"
    mpc_guess: str = "bc"
    ilqr_cost_tol: float | None = None
    ilqr_line_search: str = "parallel"
    episode_batching: str = "vmap"
    terminal_value: float = 0.0
    value_discount: float = 0.99
    value_bandwidth: float = 0.3

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {list(TASKS)}, got {self.task!r}")
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {list(ALGOS)}, got {self.algo!r}")
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                shown = ", ".join(repr(a) for a in allowed)
                raise ValueError(f"{name} must be one of {shown}, got {getattr(self, name)!r}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ("task", "algo", "cost_init_scale", "ilqr_cost_tol", *(c[0] for c in _FLOAT_CHECKS)) or f.name in CHOICES:
                continue
            vals = v if isinstance(v, tuple) else (v,)
            zero_ok = f.name in ("n_pre", "n_dyn", "n_mpc", "bc_epochs", "ns_epochs", "disc_steps", "gen_steps")
            if not vals or any(not isinstance(x, int) or isinstance(x, bool) or x < (0 if zero_ok else 1) for x in vals):
                raise ValueError(f"{f.name} must be {'a non-negative' if zero_ok else 'a positive'} integer"
                                 f"{' tuple' if isinstance(v, tuple) else ''}, got {v!r}")
        if self.batch_size % 2:
            raise ValueError(f"batch_size must be even (B/2 real + B/2 generated), got {self.batch_size}")
        if self.gen_len > self.traj_len:
            raise ValueError(f"gen_len ({self.gen_len}) must not exceed traj_len ({self.traj_len})")
        if not (isinstance(self.cost_init_scale, (int, float)) and 0.0 < self.cost_init_scale <= 1.0):
            raise ValueError(f"cost_init_scale must lie in (0, 1], got {self.cost_init_scale!r}")
        if self.gen_rollout == "plan" and self.gen_len > self.horizon + 1:
            raise ValueError(f"gen_rollout='plan' needs gen_len <= horizon + 1, got {self.gen_len} > {self.horizon + 1}")
        if self.ilqr_cost_tol is not None and not (isinstance(self.ilqr_cost_tol, (int, float))
                                                   and 0.0 < self.ilqr_cost_tol <= 1.0):
            raise ValueError(f"ilqr_cost_tol must be None or lie in (0, 1], got {self.ilqr_cost_tol!r}")
        for name, ok, allowed in _FLOAT_CHECKS:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and ok(v)):
                raise ValueError(f"{name} must be a finite number {allowed}, got {v!r}")
        if self.gen_start == "replay" and self.algo in ("l2-mpc-s", "l2-mpc-sa"):
            raise ValueError(f"gen_start='replay' is for gan-mpc; {self.algo} compares each generated window "
                             "with the demonstrator window it starts from (use gen_start='demo')")
        if self.disc_input == "relative" and self.algo != "gan-mpc":
            raise ValueError(f"disc_input='relative' changes the discriminator, which only gan-mpc has; "
                             f"got algo={self.algo!r}")
        if self.gen_objective != "paper" and self.algo != "gan-mpc":
            raise ValueError(f"gen_objective={self.gen_objective!r} changes the GAN's generator loss, which only "
                             f"gan-mpc has; got algo={self.algo!r}")
        if self.track_target != "next_state" and self.stage_cost != "track":
            raise ValueError(f"track_target={self.track_target!r} sets the track cost's targets; "
                             f"stage_cost={self.stage_cost!r} reads none (use stage_cost='track')")
        if self.state_mask == "partial" and self.task != "cheetah":
            raise ValueError("state_mask='partial' is the paper's cheetah setting; use it with task=cheetah")

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class HParamsSpec:
    """The traced hyperparameters' fields and defaults (:class:`ganmpc_jax.config.HParams` is this
    as a pytree; each value a float scalar, batched with a leading axis to sweep).

    Attributes:
      lr: learning rate of the cost (generator) and discriminator (ours: 1e-3; the paper's 1e-5
        leaves the discriminator at chance: BENCHMARKS.md).
      lr_dyn / lr_bc / lr_ns: learning rates of the dynamics, BC and N_Psi fits (ours: 1e-3; with
        the paper's 1e-5 two pre-training epochs leave the dynamics model untrained).
      clip: global gradient-norm clipping of every Adam (ours: 1.0).
      r1: R1 penalty weight on real samples (ours: 1.0).
      polyak: share of the previous generator parameters kept after each update (the authors' 0.9).
      gamma: terminal cost weight (paper: 1).
      action_weight: weight of the engineered action penalty (ours: 0.3 against the BC guess; 0.01,
        an effort penalty, with the ``flow`` cost of pendulum's ``configs`` file; see
        ``TrainConfig.action_ref``).
      alpha_lr_scale: the learning rate of the cost weight's logit (``alpha = sigmoid(logit)``, the
        learned term's share) as a multiple of ``lr``; the terminal net keeps ``lr`` (ours: 1, one
        rate for all, as the paper; 0 freezes the weight at its start). With 10 generator steps
        through Polyak 0.9 the logit moves at most ~``lr`` per iteration at 1 (BENCHMARKS.md,
        "the cost weight's step budget").
    """

    lr: float = 1e-3
    lr_dyn: float = 1e-3
    lr_bc: float = 1e-3
    lr_ns: float = 1e-3
    clip: float = 1.0
    r1: float = 1.0
    polyak: float = 0.9
    gamma: float = 1.0
    action_weight: float = 0.3
    alpha_lr_scale: float = 1.0


STATIC_KEYS = tuple(f.name for f in dataclasses.fields(TrainConfig))
HPARAM_KEYS = tuple(f.name for f in dataclasses.fields(HParamsSpec))

# A complete run (every stage) at tiny sizes: for tests and first-time users, minutes on a laptop CPU.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "smoke": dict(num_demos=4, traj_len=40, n_pre=1, n_dyn=1, n_mpc=2, horizon=5, gen_len=5,
                  batch_size=8, dyn_hidden=(32, 32), cost_hidden=(32, 32), policy_hidden=(32, 32),
                  next_state_hidden=(32, 32), disc_hidden=16, ilqr_iterations=3, bc_epochs=2,
                  ns_epochs=2, disc_steps=5, gen_steps=2, eval_episodes=4, eval_len=50),
    # The paper read literally (the task's ``ours`` choices left out: ``PRESETS_WITHOUT_OURS``) where
    # it is silent or where our measured choices differ (see BENCHMARKS.md, "Choices"): Glorot
    # terminal cost, effort penalty, Algorithm 1's one step each at lr 1e-5, receding-horizon
    # generator rollouts, N_Psi's path as the target, cold solves of the full iLQR budget with the
    # parallel line search.
    "paper-literal": dict(lr=1e-5, disc_steps=1, gen_steps=1, gen_rollout="receding", action_ref="zero",
                          action_weight=0.01, cost_init_scale=1.0, stage_cost="track", mpc_guess="bc",
                          ilqr_cost_tol=None, ilqr_line_search="parallel"),
}

# Presets that start from the paper's settings alone, without a task's ``ours`` choices (pendulum's
# ``flow`` cost and terminal value, cartpole's dynamics epochs): what the paper says, read literally.
PRESETS_WITHOUT_OURS = frozenset({"paper-literal"})


@functools.lru_cache(maxsize=None)
def _task_text(task: str) -> str:
    return importlib.resources.files("ganmpc_jax.configs").joinpath(f"{task}.json").read_text()


def _task_file(task: str) -> dict[str, Any]:
    """The installed ``ganmpc_jax.configs/<task>.json`` (a fresh copy each call)."""
    if task not in TASKS:
        raise ValueError(f"task must be one of {list(TASKS)}, got {task!r}")
    return json.loads(_task_text(task))


def our_settings(task: str, physics: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Our measured choices for ``task`` (``configs/<task>.json``'s ``ours.settings``), then those of
    each ``ours.by_physics`` entry whose ``physics`` the imitator's ``physics`` matches (both with
    the task's defaults filled in; ``None``: the demonstrator's body), applied after the paper's
    settings and before a preset; empty where the library defaults are used. A per-physics entry
    may set traced hyperparameters only, so that one sweep over physics still compiles once.

    Raises:
      ValueError: bad physics keywords (:func:`check_physics`), or an entry setting a static key."""
    ours = _task_file(task).get("ours", {})
    out = dict(ours.get("settings", {}))
    entries = ours.get("by_physics", [])
    if entries:
        imitator = check_physics(task, physics or {})
        for entry in entries:
            static = sorted(set(entry["settings"]) - set(HPARAM_KEYS))
            if static:
                raise ValueError(f"configs/{task}.json: ours.by_physics may set hyperparameters only, got {static}")
            if check_physics(task, entry["physics"]) == imitator:
                out.update(entry["settings"])
    return out


def paper_settings(task: str) -> dict[str, Any]:
    """The paper's settings of ``task`` as read from the installed ``ganmpc_jax.configs``."""
    return _task_file(task)["settings"]


# -- Physics keywords and demonstrator settings (configs/<task>.json's "physics" and "expert") ----

def physics_spec(task: str) -> dict[str, tuple[Any, ...] | None]:
    """The physics keywords of ``task``, in the file's order: ``None`` for a multiplier of
    dm_control's default (finite, > 0, default 1), else the allowed values (the first the default).

    ``configs/<task>.json`` declares them (JAX-free, so the CLI builds its flags from it); the env
    module ``ganmpc_jax.envs.<task>`` implements them, and its ``edit`` must take exactly these
    keywords (checked when the task is built)."""
    return dict(_physics_items(task))


@functools.lru_cache(maxsize=None)
def _physics_items(task: str) -> tuple[tuple[str, tuple[Any, ...] | None], ...]:
    # Parsed once per task: env properties (``Task.multipliers``, ``.choices``) read it on every access.
    return tuple((k, tuple(v["values"]) if "values" in v else None) for k, v in _task_file(task)["physics"].items())


def physics_doc(task: str, keyword: str) -> str:
    """What a physics keyword changes, as ``configs/<task>.json`` says it."""
    entry = _task_file(task)["physics"][keyword]
    return entry.get("multiplier") or entry.get("doc", "")


def physics_revision(task: str, physics: Mapping[str, Any]) -> int:
    """Which definition of a variant a result was measured with: the highest ``revision`` that
    ``configs/<task>.json`` gives a keyword ``physics`` sets away from its default (1 where none
    does). A keyword's revision goes up when what its values simulate changes (the cheetah's
    ``broken_ankle``: 2 since session 33), so a table record or saved seed of the old definition is
    not taken for the new one."""
    defaults, entries = check_physics(task, {}), _task_file(task)["physics"]
    changed = [name for name, value in check_physics(task, physics).items() if value != defaults[name]]
    return max((int(entries[name].get("revision", 1)) for name in changed), default=1)


def physics_today(task: str, physics: Mapping[str, Any], revision: int) -> dict[str, Any]:
    """The physics keywords that simulate today what ``physics`` simulated when it was recorded
    under ``revision`` (a run folder's ``physics_revision``): each value a keyword's later
    revisions renamed (``configs/<task>.json``'s ``renamed``: revision -> {old value: today's}) is
    replaced, so that a run of the cheetah's ``broken_ankle="back"`` from revision 1 evaluates,
    renders and resumes as the ``back_limp`` it was trained on.

    ``revision`` is one number for the whole variant (the highest of its keywords',
    :func:`physics_revision`), so a keyword is renamed from ``revision`` on; that is exact while at
    most one keyword of a task has ever been revised (today: the cheetah's ``broken_ankle``).

    Raises:
      ValueError: ``revision`` is not a whole number >= 1, or is newer than this version of the
        library knows for ``physics`` (also for an unknown keyword or value: :func:`check_physics`)."""
    if isinstance(revision, bool) or not isinstance(revision, int) or revision < 1:
        raise ValueError(f"physics_revision must be a whole number >= 1, got {revision!r}")
    known = physics_revision(task, physics)
    if revision > known:
        raise ValueError(f"{task} physics {dict(physics)} were recorded under revision {revision} of their "
                         f"definition; this version of ganmpc-jax knows revision {known} at most for them (upgrade it)")
    entries, out = _task_file(task)["physics"], dict(physics)
    for name, value in physics.items():
        entry = entries[name]
        for r in range(revision, int(entry.get("revision", 1))):
            value = entry.get("renamed", {}).get(str(r), {}).get(value, value)
        out[name] = value
    return out


def check_multiplier(task: str, name: str, value: Any) -> float:
    """A physics multiplier as a float; ``ValueError`` naming it unless a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{task} physics keyword {name} must be a real number (a finite positive multiplier of "
                         f"dm_control's default), got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{task} physics keyword {name} must be a finite positive multiplier of dm_control's "
                         f"default (> 0, not inf or nan), got {value!r}")
    return value


def check_physics(task: str, physics: Mapping[str, Any]) -> dict[str, Any]:
    """The one check of physics keywords: every keyword of ``task`` -> its validated value, defaults
    filled in.

    Raises:
      ValueError: an unknown task or keyword, a multiplier that is not a finite positive number, or
        a categorical value not among those allowed; the message names it and what is allowed.
    """
    spec = physics_spec(task)
    unknown = sorted(set(physics) - set(spec))
    if unknown:
        raise ValueError(f"unknown physics keyword(s) {', '.join(unknown)} for task {task!r}; "
                         f"allowed: {', '.join(spec)}")
    out: dict[str, Any] = {}
    for name, allowed in spec.items():
        if allowed is None:
            out[name] = check_multiplier(task, name, physics.get(name, 1.0))
            continue
        value = physics.get(name, allowed[0])
        if not any(value is a or (isinstance(value, str) and value == a) for a in allowed):
            raise ValueError(f"{task} physics keyword {name} must be one of {list(allowed)}, got {value!r}")
        out[name] = value
    return out


def paper_table(task: str) -> list[dict[str, Any]]:
    """The paper's result table of ``task``: ``[{physics, paper: {algo: [mean, std]}}]``
    (``configs/<task>.json``'s ``table``)."""
    return _task_file(task)["table"]["rows"]


def paper_table_note(task: str) -> str | None:
    """What to know before comparing ``task``'s cells with the paper's (``configs/<task>.json``'s
    ``table.note``: where the paper's imitators may not be the bodies their labels name), or None."""
    return _task_file(task)["table"].get("note")


def expert_settings(task: str) -> dict[str, Any]:
    """The demonstrator's training settings of ``task`` (``configs/<task>.json``'s ``expert``)."""
    s = dict(_task_file(task)["expert"]["settings"])
    s["hidden"] = tuple(s["hidden"])
    return s
