#!/bin/bash
# session 46, core 1: after the resumed L2-MPC-S cells (cells46a), the gen_start=replay,disc_input=relative arm.
while pgrep -f cells.s45.sh > /dev/null; do sleep 20; done
bash /work/main/bench_notes/session46/arm.s46.sh s46_replay_rel "--set eval_episodes=8,gen_start=replay,disc_input=relative"
