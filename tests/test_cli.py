"""The CLI end to end at tiny sizes: a run folder, resume equal to an uninterrupted run,
re-evaluation, the library policy driving dm_control's own env, and one-line errors."""

import json
import shutil
import subprocess
import sys

import jax
import numpy as np
import pytest

from ganmpc_jax import cli, evaluate, load_policy
from ganmpc_jax.runs import load_state

TINY_FLAGS = ["--num-demos", "4", "--traj-len", "20", "--n-mpc", "2", "--horizon", "3", "--gen-len", "3",
              "--batch-size", "4", "--dyn-hidden", "16,16", "--cost-hidden", "16,16", "--policy-hidden", "16",
              "--next-state-hidden", "16", "--disc-hidden", "8", "--ilqr-iterations", "2", "--bc-epochs", "1",
              "--ns-epochs", "1", "--eval-episodes", "2", "--eval-len", "10", "--lr", "1e-3"]


def _train(out, demo_file, *extra):
    return cli.main(["train", "--task", "pendulum", "--pole-mass", "2", "--preset", "smoke", "--seed", "3",
                     "--demos", str(demo_file), "--out", str(out), *TINY_FLAGS, *extra])


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, pendulum_demo_file):
    out = tmp_path_factory.mktemp("runs") / "a"
    assert _train(out, pendulum_demo_file) == 0
    return out


def test_run_folder_contents(run_dir):
    resolved = json.loads((run_dir / "config.json").read_text())
    assert resolved["physics"] == {"pole_mass": 2.0} and resolved["config"]["n_mpc"] == 2
    lines = (run_dir / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(x)["iteration"] for x in lines] == [1, 2]
    assert sorted(p.name for p in (run_dir / "checkpoints").iterdir() if p.name.isdigit()) == ["0", "1", "2"]
    assert list(run_dir.glob("events.out.tfevents.*"))
    ev = json.loads((run_dir / "eval.json").read_text())
    for key in ("mean", "std", "episodes", "demonstrator_return", "relative_reward"):
        assert key in ev
    assert ev["episodes"] == 2 and len(ev["returns"]) == 2
    assert ev["mean"] == pytest.approx(np.mean(ev["returns"]))


def test_resume_equals_uninterrupted(run_dir, tmp_path, pendulum_demo_file):
    out = tmp_path / "b"
    shutil.copytree(run_dir, out)
    # Interrupt after iteration 1: drop the last checkpoint and its metrics line.
    shutil.rmtree(out / "checkpoints" / "2")
    lines = (out / "metrics.jsonl").read_text().splitlines()
    (out / "metrics.jsonl").write_text(lines[0] + "\n")
    (out / "eval.json").unlink()
    # a folder written before a hyperparameter was added resumes (the field read at its default)
    resolved = json.loads((out / "config.json").read_text())
    assert resolved["hparams"].pop("alpha_lr_scale") == 1.0
    (out / "config.json").write_text(json.dumps(resolved))
    assert _train(out, pendulum_demo_file, "--resume", "--no-eval") == 0
    *_, step_a, state_a = load_state(run_dir)
    *_, step_b, state_b = load_state(out)
    assert step_a == step_b == 2
    for a, b in zip(jax.tree.leaves(state_a), jax.tree.leaves(state_b)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert [json.loads(x)["rollout_return"] for x in (out / "metrics.jsonl").read_text().splitlines()] == \
        [json.loads(x)["rollout_return"] for x in (run_dir / "metrics.jsonl").read_text().splitlines()]


def test_existing_run_is_not_overwritten(run_dir, pendulum_demo_file, capsys):
    before = (run_dir / "config.json").read_text()
    assert _train(run_dir, pendulum_demo_file) == 2
    assert "--resume" in capsys.readouterr().err
    assert (run_dir / "config.json").read_text() == before


def test_eval_command_reevaluates_and_keeps_the_training_record(run_dir, capsys):
    before = (run_dir / "eval.json").read_text()
    assert cli.main(["eval", str(run_dir), "--episodes", "2", "--seed", "7"]) == 0
    assert (run_dir / "eval.json").read_text() == before  # the training-time record stays
    ev = json.loads((run_dir / "eval-2-7-2.json").read_text())
    assert ev["checkpoint"] == 2 and ev["episodes"] == 2 and ev["seed"] == 7 and ev["device"] and "jax" in ev["versions"]
    assert "relative reward" in capsys.readouterr().out
    # Without --seed: the run's own evaluation key, the one its training-time evaluation used.
    assert cli.main(["eval", str(run_dir)]) == 0
    own = json.loads((run_dir / f"eval-2-{evaluate.eval_seed(3)}-{ev['episodes']}.json").read_text())
    assert own["returns"] == pytest.approx(json.loads(before)["returns"], rel=1e-5)


def test_load_policy_drives_dm_control(run_dir):
    from dm_control import suite

    policy = load_policy(run_dir)
    act = jax.jit(policy.act)
    env = suite.load("pendulum", "swingup", task_kwargs={"random": 0})
    ts = env.reset()
    obs = np.concatenate([np.ravel(v) for v in ts.observation.values()]).astype(np.float32)
    carry = policy.init(obs)
    for _ in range(3):
        carry, action = act(carry, obs)
        action = np.asarray(action)
        assert action.shape == (1,) and np.all(np.abs(action) <= 1.0)
        ts = env.step(action)
        obs = np.concatenate([np.ravel(v) for v in ts.observation.values()]).astype(np.float32)
    assert int(carry.steps) == 3 and bool(carry.started)  # the carry holds the last plan (the warm start)


@pytest.mark.parametrize("argv, needle", [
    (["train", "--task", "walker"], "--task"),
    (["train", "--task", "pendulum", "--pole-mass", "0"], "--pole-mass"),
    (["train", "--task", "pendulum", "--pole-mass", "nan"], "--pole-mass"),
    (["train", "--task", "pendulum", "--torso-mass", "2"], "does not apply"),
    (["train", "--task", "pendulum", "--bogus-flag"], "--bogus-flag"),
    (["train", "--task", "pendulum", "--demos", "/nonexistent/demos.npz"], "not found"),
    (["eval", "/nonexistent/run"], "not a run folder"),
    (["eval", "/nonexistent/run", "--episodes", "0"], "--episodes must be >= 1"),
    (["train", "--task", "pendulum", "--out", "{tmp}/a-file/r"], "not a writable folder"),
])
def test_bad_input_is_one_line_exit_2(argv, needle, capsys, tmp_path):
    (tmp_path / "a-file").write_text("")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if argv[0] == "train" and "--out" not in argv:
        argv = argv + ["--out", str(tmp_path / "r")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "r" / "config.json").exists()


def test_every_override_flag_has_help_with_its_default():
    parser = cli._parser()
    train = next(a for a in parser._subparsers._group_actions[0].choices.values() if a.prog.endswith("train"))
    group = next(g for g in train._action_groups if g.title.startswith("overrides"))
    assert len(group._group_actions) >= 30
    for action in group._group_actions:
        assert action.help and "default" in action.help and len(action.help) > 25, action.option_strings


def test_default_run_folders_keep_presets_apart():
    paper = cli._default_out("pendulum", "gan-mpc", {"pole_mass": 3.0}, 0)
    smoke = cli._default_out("pendulum", "gan-mpc", {"pole_mass": 3.0}, 0, "smoke")
    assert paper.name == "pendulum_gan-mpc_pole_mass3_s0" and smoke.name == "pendulum_gan-mpc_pole_mass3_s0_smoke"


def test_bad_input_from_a_shell_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "ganmpc_jax.cli", "train", "--task", "pendulum",
                           "--pole-mass", "-1", "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = [x for x in proc.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.slow  # another full compile; CI's 15 minutes keep it out of the fast step
def test_chunked_evaluation_equals_one_call(run_dir):
    """The CLI's evaluation in pieces (for its progress bar) gives the one-call returns."""
    from ganmpc_jax.train import compiled, policy_of

    _, models, hparams, physics, data, _, state = load_state(run_dir)
    policy = policy_of(state, hparams)
    whole = np.asarray(compiled(models).evaluate(jax.random.PRNGKey(11), policy, physics, 2, 10))
    pieces = cli._evaluate(models, policy, physics, 11, 2, 10, data.demo_return)
    np.testing.assert_allclose(pieces["returns"], whole, rtol=1e-5, atol=1e-5)
    assert pieces["compile_s"] > 0 and pieces["episodes"] == 2


def test_help_and_argument_errors_need_no_jax():
    """--help and a bad flag answer from the JAX-free settings: no heavy import, no import chatter."""
    code = ("import sys\nfrom ganmpc_jax import cli\n"
            "for argv in (['--help'], ['train', '--help'], ['train', '--task', 'walker'],\n"
            "             ['reproduce', '--table', 'walker']):\n"
            "    try:\n        cli.main(argv)\n    except SystemExit:\n        pass\n"
            "heavy = sorted(m for m in ('jax', 'mujoco', 'flax', 'orbax', 'brax') if m in sys.modules)\n"
            "print('HEAVY', heavy)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.splitlines()[0].startswith("usage: ganmpc-jax"), proc.stdout[:200]
    assert "HEAVY []" in proc.stdout, proc.stdout[-300:]
    assert "warp" not in proc.stdout + proc.stderr
    assert "invalid choice: 'walker'" in proc.stderr
    assert "argument --table: unknown ['walker']" in proc.stderr


def test_flags_and_their_allowed_values_come_from_one_declaration():
    """The physics flags are the tasks' configs/<task>.json keywords; string settings' choices are
    settings.CHOICES, which TrainConfig's check also reads."""
    from ganmpc_jax import settings

    parser = cli._parser()
    train = next(a for a in parser._subparsers._actions if a.dest == "command").choices["train"]
    by_dest = {a.dest: a for a in train._actions}
    declared = {k for t in settings.TASKS for k in settings.physics_spec(t)}
    assert declared == {"pole_mass", "cart_mass", "cart_size", "torso_mass", "broken_ankle"} <= set(by_dest)
    assert by_dest["broken_ankle"].choices == ["front", "back", "front_limp", "back_limp"]
    for key, allowed in settings.CHOICES.items():
        assert by_dest[key].choices == [a for a in allowed if a is not None], key
        with pytest.raises(ValueError, match=f"{key} must be one of"):
            settings.TrainConfig(task="pendulum", **{key: "nope"})
    assert settings.check_physics("cheetah", {"torso_mass": 2}) == {"torso_mass": 2.0, "broken_ankle": None}
    with pytest.raises(ValueError, match="unknown physics keyword.*pole_mas.*allowed: pole_mass"):
        settings.check_physics("pendulum", {"pole_mas": 2.0})


@pytest.mark.slow
def test_render_writes_a_video_of_the_policy_beside_the_demonstrator(run_dir, tmp_path, capsys):
    imageio = pytest.importorskip("imageio.v2")
    out = tmp_path / "v.mp4"
    assert cli.main(["render", str(run_dir), "--steps", "6", "--out", str(out)]) == 0
    assert "7 frames" in capsys.readouterr().out
    frames = [f for f in imageio.get_reader(out)]
    assert len(frames) == 7 and frames[0].shape[1] > frames[0].shape[0]  # two views side by side
    assert frames[0].std() > 1.0  # not a blank frame


def test_compile_cache_folder_flag_and_off_switch(tmp_path, monkeypatch):
    before = jax.config.jax_compilation_cache_dir
    try:
        args = cli._parser().parse_args(["eval", "somewhere", "--compile-cache", str(tmp_path / "c")])
        assert cli._enable_compile_cache(args) == tmp_path / "c" and (tmp_path / "c").is_dir()
        assert jax.config.jax_compilation_cache_dir == str(tmp_path / "c")
        monkeypatch.setenv("GANMPC_JAX_CACHE", str(tmp_path / "env"))
        assert cli._enable_compile_cache(cli._parser().parse_args(["eval", "x"])) == tmp_path / "env"
        assert cli._enable_compile_cache(cli._parser().parse_args(["eval", "x", "--no-compile-cache"])) is None
        (tmp_path / "file").write_text("")
        with pytest.raises(cli.CliError, match="--compile-cache"):
            cli._enable_compile_cache(cli._parser().parse_args(["eval", "x", "--compile-cache",
                                                                str(tmp_path / "file" / "sub")]))
    finally:
        jax.config.update("jax_compilation_cache_dir", before)


def test_help_says_what_each_float_allows_and_each_tasks_own_default():
    """A flag's help names the range its check enforces and the per-task `ours` value that replaces
    the library default (``--terminal-value`` is >= 0, not "in (0, 1]", and 10 for pendulum)."""
    text = " ".join(cli._parser()._subparsers._group_actions[0].choices["train"].format_help().split())
    assert "(>= 0; default 0; ours: pendulum 10)" in text
    assert "(> 0; default 0.3)" in text  # --value-bandwidth
    assert "ours: pendulum flow)" in text  # --stage-cost: a string choice


def _bin_script(name):
    import importlib.util
    import pathlib

    spec = importlib.util.spec_from_file_location(name, pathlib.Path(__file__).parents[1] / "bin" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dyn_fit_probe_measures_independent_members_by_their_mean_prediction(run_dir, capsys):
    """``bin/dyn_fit_probe.py``'s independent members are measured as the library's ensemble is
    (``train.dynamics_error`` of their mean prediction): two equal members are the one model, two
    unequal ones have a one-step error below their own errors' mean (Jensen); a recipe it does not
    know is one line naming the allowed ones."""
    from ganmpc_jax import train

    probe = _bin_script("dyn_fit_probe")
    _, models, _, _, _, _, state = load_state(run_dir)
    obs, actions, H = state.buffer_obs[:1], state.buffer_actions[:1], models.config.horizon
    one = np.asarray(train.dynamics_error(models.dynamics, state.dyn, obs, actions, H))
    np.testing.assert_allclose(probe._ensemble_error(models, [state.dyn, state.dyn], obs, actions, H), one, rtol=1e-5)
    other = state.dyn._replace(net=jax.tree.map(lambda w: 0.5 * w, state.dyn.net))
    two = float(probe._ensemble_error(models, [state.dyn, other], obs, actions, H)[0])
    alone = float(train.dynamics_error(models.dynamics, other, obs, actions, H)[0])
    assert two < (float(one[0]) + alone) / 2 and abs(alone - float(one[0])) > 1e-6
    with pytest.raises(SystemExit) as err:
        probe.main([str(run_dir), "--recipes", "default,bagging"])
    assert err.value.code == 2 and "unknown recipe(s) ['bagging']; allowed: default, demomix" in capsys.readouterr().err


def test_dyn_fit_probe_replays_a_runs_fits_episode_by_episode(run_dir):
    """Every recipe measures each episode of the run's replay set before fitting on it: recipes
    that share the pre-training agree on the first episode and part after their first fits."""
    probe = _bin_script("dyn_fit_probe")
    res = probe.probe(str(run_dir), ["default", "demomix", "ens5"], log=lambda s: None)
    rec = res["recipes"]
    assert res["episodes"] >= 2 and set(rec) == {"default", "demomix", "ens5"}
    assert all(np.isfinite(rec[r]["heldout"]).all() and np.isfinite(rec[r]["heldout_h"]).all() for r in rec)
    assert rec["default"]["heldout"][0] == rec["demomix"]["heldout"][0]  # the same model, unfitted on replay
    assert rec["default"]["heldout"][1:] != rec["demomix"]["heldout"][1:]  # fitted on other batches
    assert rec["ens5"]["heldout"][0] != rec["default"]["heldout"][0]  # five pre-trained members


def test_diagnose_learned_ablation_evaluates_a_run_with_and_without_its_learned_term(run_dir, capsys):
    """``bin/diagnose.py --learned-ablation``: the trained policy's returns are the library's
    evaluation of it on the same key, the ablated one's learned term is zero, the paired difference
    is the two returns', and no relative reward is made up where the demonstrator's return is 0 (the
    tiny run's 10 steps)."""
    from ganmpc_jax.models import without_learned_term
    from ganmpc_jax.train import compiled, policy_of

    diagnose = _bin_script("diagnose")
    diagnose.learned_ablation(str(run_dir), 2, 10)
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    resolved, models, hparams, physics, data, _, state = load_state(run_dir)
    policy = policy_of(state, hparams)
    key = jax.random.PRNGKey(500_000 + int(resolved["seed"]))
    trained = np.asarray(compiled(models).evaluate(key, policy, physics, 2, 10))
    np.testing.assert_allclose(out["trained"]["returns"], trained.round(1), atol=0.051)
    ablated = without_learned_term(policy.cost)
    assert all(not np.any(np.asarray(w)) for p, w in jax.tree_util.tree_flatten_with_path(ablated.net)[0]
               if any(getattr(k, "key", None) == "out" for k in p))
    diff = np.asarray(out["trained"]["returns"]) - np.asarray(out["without_learned"]["returns"])
    np.testing.assert_allclose(out["trained_minus_without"]["mean_return"], diff.mean(), atol=0.11)
    demo = float(data.demo_return)
    assert out["trained"]["relative"] == (None if demo <= 0 else pytest.approx(trained.mean() / demo, abs=1e-3))
    assert out["episodes"] == 2 and out["seed"] == 3 and out["eval_key"] == 500_003
