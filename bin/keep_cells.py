#!/usr/bin/env python3
"""Keeps table cells run outside the repository: copies each cell folder's records into the
repository and merges the cells into the table.

A cell folder is what ``ganmpc-jax reproduce --out DIR`` wrote (``DIR/<table>.json`` and
``DIR/runs/<table>/<cell>/seed*/``), run apart so that several cells can run side by side. For each
folder this copies into ``DEST/<folder name>/``: the table file, the folder's log (``DIR.log`` beside
it, or ``DIR/reproduce.log``; renamed ``reproduce.log``) and each seed's small JSON records
(``config.json``, ``metrics.json``, ``trained.json``, ``eval-*.json``; not the checkpoints) under
``<cell run folder>/seed<N>/``, then merges every folder into ``RESULTS/<table>.json``, ``.md``
and ``.png`` in one step (``reproduce --merge``). A folder without its table file (a cell not yet
evaluated) stops it before anything is copied; one with a bad table file leaves ``RESULTS`` as it was.

    python bin/keep_cells.py --table cheetah --dest bench_notes/session33 /work/cells/ch33_l2s_m2
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys

from ganmpc_jax import settings

SEED_RECORDS = ("config.json", "metrics.json", "trained.json", "eval-*.json")


def keep(table: str, folder: pathlib.Path, dest: pathlib.Path) -> list[pathlib.Path]:
    """Copies one cell folder's records (it holds ``<table>.json``: `main` checks) into
    ``dest/<folder name>/``; returns the files written."""
    source = folder / f"{table}.json"
    out = dest / folder.name
    out.mkdir(parents=True, exist_ok=True)
    written = [pathlib.Path(shutil.copy2(source, out / source.name))]
    for log in (folder.with_name(folder.name + ".log"), folder / "reproduce.log"):
        if log.is_file():
            written.append(pathlib.Path(shutil.copy2(log, out / "reproduce.log")))
            break
    for seed in sorted((folder / "runs" / table).glob("*/seed*")):
        if not seed.is_dir():
            continue
        to = out / seed.parent.name / seed.name  # the cell's run folder, then the seed (a folder may hold several cells)
        to.mkdir(parents=True, exist_ok=True)
        for pattern in SEED_RECORDS:
            for f in sorted(seed.glob(pattern)):
                written.append(pathlib.Path(shutil.copy2(f, to / f.name)))
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folders", nargs="+", type=pathlib.Path, help="cell folders (each a reproduce --out)")
    p.add_argument("--table", required=True, choices=settings.TASKS)
    p.add_argument("--dest", required=True, type=pathlib.Path, help="where the records go (e.g. bench_notes/sessionNN)")
    p.add_argument("--results", type=pathlib.Path, default=pathlib.Path("results"),
                   help="the table folder to merge into (default: results)")
    args = p.parse_args(argv)
    from ganmpc_jax import cli  # after argparse, so --help needs no JAX

    missing = [f for f in args.folders if not (f / f"{args.table}.json").is_file()]
    if missing:
        print(f"keep_cells: no {args.table}.json in {', '.join(map(str, missing))} (not finished?); "
              f"nothing copied or merged", file=sys.stderr)
        return 2
    for folder in args.folders:
        files = keep(args.table, folder, args.dest)
        print(f"{folder}: {len(files)} file(s) -> {args.dest / folder.name}")
    # the CLI's own merge: every source read and checked before the table is written, then .md and .png
    return cli.main(["reproduce", "--table", args.table, "--merge", ",".join(map(str, args.folders)),
                     "--out", str(args.results)])


if __name__ == "__main__":
    sys.exit(main())
