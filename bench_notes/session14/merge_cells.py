"""Merges table records made in separate `--out` folders (cells run side by side, one per core)
into one table file, each new record replacing the one of the same cell (algorithm, variant,
preset, seed count, overrides), then rewrites the table's markdown and chart.

    python bench_notes/session14/merge_cells.py pendulum results /tmp/s14/cells/p1 /tmp/s14/cells/p2
"""

import json
import pathlib
import sys

from ganmpc_jax import reproduce


def key(r):
    return (r["algo"], json.dumps(r["variant"], sort_keys=True), r.get("preset"), len(r["seeds"]),
            json.dumps(r.get("overrides") or {}, sort_keys=True))


def main(table, out, *sources):
    out = pathlib.Path(out)
    path = out / f"{table}.json"
    records = json.loads(path.read_text())
    for src in sources:
        for new in json.loads((pathlib.Path(src) / f"{table}.json").read_text()):
            at = [i for i, r in enumerate(records) if key(r) == key(new)]
            records = ([r for r in records[: at[0]]] + [new] + [r for r in records[at[0] + 1:] if key(r) != key(new)]
                       if at else records + [new])  # in the old record's place, else at the end
            print(f"{new['label']} {new['algo']}: {new['mean']:.3f} +- {new['std']:.3f} from {src}")
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(records, indent=1))
    tmp.replace(path)
    reproduce.write_markdown(table, records, out / f"{table}.md")
    reproduce.write_chart(table, records, out / f"{table}.png")


if __name__ == "__main__":
    main(*sys.argv[1:])
