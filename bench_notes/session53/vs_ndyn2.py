"""Each cell of the n_dyn-20 pendulum table (results/ndyn20/pendulum.json) against the same cell of
the table with the paper's n_dyn 2 (results/pendulum.json), seed for seed by the adoption rule.
    python bench_notes/session53/vs_ndyn2.py"""
import json

from ganmpc_jax.compare import paired_verdict

old = {(r["algo"], r["label"]): r for r in json.load(open("results/pendulum.json"))}
new = {(r["algo"], r["label"]): r for r in json.load(open("results/ndyn20/pendulum.json"))}
print("| cell | n_dyn 2 (per seed) | n_dyn 20 (per seed) | difference | higher | verdict | devices |")
print("|---|---|---|---|---|---|---|")
for (algo, lab), r in sorted(new.items(), key=lambda kv: (kv[0][1], kv[0][0])):
    o = old[algo, lab]
    v = paired_verdict([a - b for a, b in zip(r["seed_means"], o["seed_means"])])
    f = lambda xs: " / ".join(f"{x:.3f}" for x in xs)  # noqa: E731
    print(f"| {lab} {algo} | {f(o['seed_means'])} | {f(r['seed_means'])} | {v['diff']:+.3f} +- {v['spread']:.3f} | "
          f"{v['above']}/{v['n']} | {v['verdict']} | {o['device']} -> {r['device']} |")
