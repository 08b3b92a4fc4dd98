"""Episode-by-episode pairs: `terminal_value=10` against the default on the same training seeds and
evaluation keys, from the committed run records. `python bench_notes/session13/paired.py` (repo root)."""

import json
import pathlib

import numpy as np

B = pathlib.Path("bench_notes")


def returns(path, name=None):
    d = json.loads((B / path).read_text())
    if name is not None:  # a sweep's summary.json: the named run
        d = next(r for r in d["runs"] if r["name"] == name)
    return np.asarray(d["returns"], np.float64)


PAIRS = {  # imitator: [(default's returns, the term's returns)], one pair per training seed
    "P1": [(returns(f"session6/aref1base/pole_mass1_s{s}/eval.json"), returns(f"session12/tv10_p1/pole_mass1_s{s}/eval.json"))
           for s in (101, 102)],  # seed 100's default episodes are not in a committed record
    "P2": [(returns(f"session13/def_p2/pole_mass2_s{s}/eval.json"), returns(f"session13/tv10_p2/pole_mass2_s{s}/eval.json"))
           for s in (100, 101, 102)],
    "P3": [(returns("session5/ganprobe/summary.json", "pole_mass3_lr0.001_polyak0.9_s100"),
            returns("session12/tv10_p3/pole_mass3_s100/eval.json"))]
          + [(returns(f"session6/aref3base/pole_mass3_s{s}/eval.json"), returns(f"session12/tv10_p3/pole_mass3_s{s}/eval.json"))
             for s in (101, 102)],
    "P4": [(returns("session13/def_p4/pole_mass4_s100/eval.json"), returns("session13/tv10_p4/pole_mass4_s100/eval.json"))],
}



def report(pairs_by_imitator):
    for imitator, pairs in pairs_by_imitator.items():
        d = np.concatenate([t - a for a, t in pairs])
        se = d.std(ddof=1) / np.sqrt(len(d))
        print(f"{imitator}: {len(d)} pairs, better {(d > 0).sum()}, worse {(d < 0).sum()}, "
              f"mean return change {d.mean():+.1f} (standard error {se:.1f})")


if __name__ == "__main__":
    report(PAIRS)
