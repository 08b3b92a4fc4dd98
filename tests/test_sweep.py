"""`ganmpc-jax sweep`: a grid of physics x hyperparameters x seeds in one vmapped call, equal to
runs made one at a time; a folder per point and a summary."""

import json

import jax
import numpy as np
import pytest

from ganmpc_jax import cli, compare, config as config_lib, demos, envs, sweep
from ganmpc_jax.agent import make_models
from ganmpc_jax.errors import RunError
from ganmpc_jax.evaluate import eval_seed
from ganmpc_jax.train import compiled_grid, demo_data

TINY = dict(num_demos=4, traj_len=20, n_pre=1, bc_epochs=2, policy_hidden=(16,), eval_episodes=2, eval_len=10)


def test_grid_is_the_full_product():
    pts = sweep.grid({"pole_mass": [1.0, 3.0]}, {"lr_bc": [1e-4, 1e-2], "r1": [1.0]}, seeds=2)
    assert len(pts) == 8 and pts[0] == {"physics": {"pole_mass": 1.0}, "hparams": {"lr_bc": 1e-4, "r1": 1.0}, "seed": 0}
    assert len({json.dumps(p, sort_keys=True) for p in pts}) == 8
    tuning = sweep.grid({"pole_mass": [1.0]}, {}, seeds=2, first_seed=100)
    assert [p["seed"] for p in tuning] == [100, 101]


def test_sweep_points_equal_runs_made_one_at_a_time(tmp_path):
    from conftest import record_test_demos

    demo_file = record_test_demos(tmp_path / "d" / "cartpole.npz", task="cartpole")
    d = demos.load("cartpole", demo_file)
    pts = sweep.grid({"pole_mass": [1.0, 3.0]}, {"lr_bc": [1e-4, 1e-2]}, seeds=1)
    logs = []  # with progress lines (host callbacks), compared below with a run without them
    recs = sweep.run_sweep("cartpole", "bc", pts, tmp_path / "s", preset="smoke", overrides=TINY, demos=demo_file,
                           log=logs.append, quiet=False)
    assert sum("sweep: iteration 1/" in s for s in logs) == 1 and sum("checkpoints saved" in s for s in logs) == 1
    # On a CPU a point a call, each saved as its call ends: ten progress lines and one "saved" line each.
    names = [sweep._name(p) for p in pts]
    for n in names:
        assert sum(f"sweep {n}: evaluation" in s for s in logs) == 10 and sum(f"{n} evaluated in" in s for s in logs) == 1
    assert len(recs) == 4 and len({r["name"] for r in recs}) == 4
    assert len({round(r["mean"], 6) for r in recs}) > 1  # the grid points really differ
    # One point again, alone (unbatched hyperparameters and physics): the same returns.
    cfg, hp = config_lib.resolve("cartpole", "bc", "smoke", TINY)
    models = make_models(cfg)
    p = pts[3]
    one = compiled_grid(models)(jax.numpy.stack([jax.random.PRNGKey(p["seed"])]),
                                jax.numpy.stack([jax.random.PRNGKey(eval_seed(p["seed"]))]),
                                hp.replace(**p["hparams"]), envs.physics_params("cartpole", **p["physics"]),
                                demo_data(d, cfg))[0]
    np.testing.assert_allclose(recs[3]["returns"], np.asarray(one)[0], rtol=1e-4, atol=1e-4)
    folder = tmp_path / "s" / recs[3]["name"]
    assert json.loads((folder / "config.json").read_text())["hparams"]["lr_bc"] == pytest.approx(1e-2)
    # The point's folder is a run folder: `ganmpc-jax eval` restores its checkpoint and, with the
    # sweep's evaluation seed, gives the sweep's returns again.
    assert cli.main(["eval", str(folder), "--seed", str(eval_seed(p["seed"]))]) == 0
    again = json.loads((folder / f"eval-{cfg.n_mpc}-{eval_seed(p['seed'])}-2.json").read_text())
    np.testing.assert_allclose(again["returns"], recs[3]["returns"], rtol=1e-4, atol=1e-4)
    assert json.loads((folder / "eval.json").read_text())["relative_reward"] == pytest.approx(recs[3]["relative_reward"])
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert len(summary["runs"]) == 4 and "| pole_mass3_lr_bc0.01_s0 |" in (tmp_path / "s" / "summary.md").read_text()
    assert summary["settings"]["eval_len"] == 10 and len(summary["points"]) == 4  # one seed per point
    # `ganmpc-jax compare` reads this summary: against a base of its lr_bc 1e-4 points, those points
    # are level (a difference of 0) and the 1e-2 points differ by their own relative rewards' gap.
    base = tmp_path / "base"
    base.mkdir()
    (base / "summary.json").write_text(json.dumps(dict(summary, runs=[r for r in summary["runs"]
                                                                      if r["hparams"]["lr_bc"] == 1e-4])))
    found = compare.compare_sweeps(base, [tmp_path / "s"])
    assert len(found) == 4 and [c["diff"] for c in found if c["hparams"]["lr_bc"] == 1e-4] == [0.0, 0.0]
    by = {(r["physics"]["pole_mass"], r["hparams"]["lr_bc"]): r["relative_reward"] for r in recs}
    for c in found:
        m = c["physics"]["pole_mass"]
        assert c["diffs"] == [pytest.approx(by[(m, c["hparams"]["lr_bc"])] - by[(m, 1e-4)])]
    with pytest.raises(RunError, match="several hyperparameter points"):
        compare.compare_sweeps(tmp_path / "s", [base])
    # Cut short in its evaluation (no summary yet): --resume restores the points and only evaluates,
    # to the same returns; a point trained with other settings, or a sweep half saved, is refused.
    # The points evaluated keep their eval.json; one never evaluated and one whose file is corrupt are
    # evaluated (a point a call, the program of the first evaluation).
    (tmp_path / "s" / "summary.json").unlink()
    trained_at = (folder / "trained.json").stat().st_mtime_ns
    (tmp_path / "s" / names[1] / "eval.json").unlink()
    (tmp_path / "s" / names[2] / "eval.json").write_text("{")
    kept_at = (tmp_path / "s" / names[0] / "eval.json").stat().st_mtime_ns
    logs = []
    again = sweep.run_sweep("cartpole", "bc", pts, tmp_path / "s", preset="smoke", overrides=TINY, demos=demo_file,
                            log=logs.append, quiet=False, resume=True)
    assert "trained before" in logs[0] and not any("sweep: iteration" in s for s in logs)
    assert sum("unreadable" in s and names[2] in s for s in logs) == 1
    assert any("2 point(s) evaluated before" in s and "evaluating 2" in s for s in logs), logs
    assert [n for n in names if any(f"{n} evaluated in" in s for s in logs)] == names[1:3]
    assert (folder / "trained.json").stat().st_mtime_ns == trained_at
    assert (tmp_path / "s" / names[0] / "eval.json").stat().st_mtime_ns == kept_at
    np.testing.assert_allclose([r["returns"] for r in again], [r["returns"] for r in recs], rtol=1e-5, atol=1e-5)
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["trained_before"] is True and summary["evaluated_before"] == sorted([names[0], names[3]])
    with pytest.raises(RunError, match=f"{recs[0]['name']}: trained with other settings.*config differ"):
        sweep.run_sweep("cartpole", "bc", pts, tmp_path / "s", preset="smoke", overrides=dict(TINY, bc_epochs=3),
                        demos=demo_file, resume=True)
    # Cut short in its training, a call of points at a time (train_together): the points of the calls
    # that ended are restored, the others trained (two calls of one here) and every point evaluated
    # whose evaluation was not kept, to the returns of the sweep trained in one call.
    (tmp_path / "s" / "summary.json").unlink()
    for n in (names[0], names[2]):
        (tmp_path / "s" / n / "trained.json").unlink()
    kept_at = (folder / "trained.json").stat().st_mtime_ns
    logs = []
    again = sweep.run_sweep("cartpole", "bc", pts, tmp_path / "s", preset="smoke", overrides=TINY, demos=demo_file,
                            log=logs.append, resume=True, train_together=1)
    assert "2 trained before" in logs[0], logs
    assert "training the other 2 in 2 compiled calls of up to 1 point ..." in logs[0], logs
    assert [n for n in names if any(s.startswith(f"{n} trained in") for s in logs)] == [names[0], names[2]], logs
    assert (folder / "trained.json").stat().st_mtime_ns == kept_at
    assert [n for n in names if any(f"{n} evaluated in" in s for s in logs)] == [names[0], names[2]], logs
    np.testing.assert_allclose([r["returns"] for r in again], [r["returns"] for r in recs], rtol=1e-4, atol=1e-4)
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["trained_before"] is False and summary["points_trained_before"] == sorted([names[1], names[3]])
    with pytest.raises(ValueError, match="train_together must be >= 1"):
        sweep.run_sweep("cartpole", "bc", pts, tmp_path / "s2", preset="smoke", overrides=TINY, demos=demo_file,
                        train_together=0)


def test_summary_names_fixed_settings_and_averages_each_points_seeds():
    recs = [dict(name=f"pole_mass{m}_s{s}", physics={"pole_mass": m}, hparams={}, seed=s, relative_reward=r,
                 relative_std=0.1) for m, s, r in [(1.0, 100, 0.9), (1.0, 101, 1.1), (3.0, 100, 0.2), (3.0, 101, None)]]
    points = sweep._point_means(recs)
    assert [p["seeds"] for p in points] == [[100, 101], [100, 101]]
    assert points[0]["mean"] == pytest.approx(1.0) and points[0]["std"] == pytest.approx(0.1)
    assert points[1]["mean"] is None  # a seed whose relative reward is undefined leaves the mean undefined
    md = sweep._summary_md("pendulum", "gan-mpc", "paper", {"terminal_value": 10.0}, 5.0, recs, points)
    assert "Fixed settings (`--set`): terminal_value=10.0." in md
    assert "| {'pole_mass': 1.0} | as fixed | 100, 101 | 1.000 +- 0.100 |" in md  # not "defaults" under --set
    assert "| {'pole_mass': 3.0} | as fixed | 100, 101 | undefined |" in md
    assert "4 runs in" in md and "1 run in" in sweep._summary_md("pendulum", "bc", "paper", {}, 1.0, recs[:1], points[:1])
    plain = sweep._summary_md("pendulum", "bc", "paper", {}, 1.0, recs[:1], sweep._point_means(recs[:1]))
    assert "none beyond the preset's" in plain and "| defaults |" in plain
    assert "| 100 | 0.900 |" in plain  # one seed: its mean, no spread over seeds


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "--task", "pendulum", "--pole-mass", "1,0"], "--pole-mass"),
    (["sweep", "--task", "pendulum", "--lr", "1e-3,abc"], "--lr"),
    (["sweep", "--task", "pendulum", "--torso-mass", "2"], "does not apply"),
    (["sweep", "--task", "pendulum", "--set", "lr=3"], "--set"),
    (["sweep", "--task", "pendulum", "--polyak", "1.5"], "polyak"),
    (["sweep", "--task", "pendulum", "--eval-together", "0"], "--eval-together: '0': a whole number >= 1 or all"),
    (["sweep", "--task", "pendulum", "--train-together", "x"], "--train-together: 'x': a whole number >= 1 or all"),
])
def test_sweep_bad_input_is_one_line(argv, needle, capsys, tmp_path):
    assert cli.main(argv + ["--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "w").exists()


def test_sweep_never_overwrites_the_trained_points_of_one_cut_short(capsys, tmp_path):
    point = sweep.grid({"pole_mass": [2.0]}, {}, seeds=1)[0]
    kept = tmp_path / "w" / sweep._name(point) / "config.json"  # trained, then stopped before its summary
    kept.parent.mkdir(parents=True)
    kept.write_text("{}")
    assert cli.main(["sweep", "--task", "pendulum", "--pole-mass", "2", "--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "points of a sweep cut short" in err[0] and "--resume" in err[0], err
    (kept.parent / "trained.json").write_text("{}")  # a point that says it is trained, with a config of nothing
    assert cli.main(["sweep", "--task", "pendulum", "--pole-mass", "2", "--out", str(tmp_path / "w"), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trained with other settings" in err[0], err
    (tmp_path / "w" / "summary.json").write_text("{}")
    assert cli.main(["sweep", "--task", "pendulum", "--pole-mass", "2", "--out", str(tmp_path / "w"), "--resume"]) == 2
    assert "already holds a finished sweep" in capsys.readouterr().err
    assert kept.read_text() == "{}"
