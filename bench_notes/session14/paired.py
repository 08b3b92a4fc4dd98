"""Session 13's episode pairs (`terminal_value=10` against the default, same training seeds and
evaluation keys), with P4's seeds 101-102 from this session added.
`python bench_notes/session14/paired.py` (repo root)."""

import importlib.util

spec = importlib.util.spec_from_file_location("paired13", "bench_notes/session13/paired.py")
s13 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(s13)

PAIRS = dict(s13.PAIRS)
PAIRS["P4"] = PAIRS["P4"] + [(s13.returns(f"session14/def_p4/pole_mass4_s{s}/eval.json"),
                              s13.returns(f"session14/tv10_p4/pole_mass4_s{s}/eval.json")) for s in (101, 102)]

if __name__ == "__main__":
    s13.report(PAIRS)
