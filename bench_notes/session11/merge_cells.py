"""Merge the session's new cartpole cells into results/cartpole.json and rewrite the .md/.png."""
import json, pathlib, sys
from ganmpc_jax import reproduce
main = pathlib.Path("/work/main/results")
records = json.loads((main / "cartpole.json").read_text())
have = {(json.dumps(r["variant"], sort_keys=True), r["algo"]) for r in records}
for src in sys.argv[1:]:
    p = pathlib.Path(src) / "cartpole.json"
    if not p.is_file():
        continue
    for r in json.loads(p.read_text()):
        k = (json.dumps(r["variant"], sort_keys=True), r["algo"])
        if k not in have:
            records.append(r); have.add(k); print("added", r["label"], r["algo"], round(r["mean"], 3))
(main / "cartpole.json").write_text(json.dumps(records, indent=1))
print(reproduce.write_markdown("cartpole", records, main / "cartpole.md"))
reproduce.write_chart("cartpole", records, main / "cartpole.png")
