#!/bin/bash
# session 47, core 1: after the baseline arm on seeds 103-105 (pid $1), the cost weight given a rate
# of its own on the cheetah (GAN-MPC M2 F1 B0, training seeds 100-102, 8 episodes a seed, against
# session 45's baseline on the same seeds), sweep only.
while kill -0 "$1" 2>/dev/null; do sleep 30; done
bash /work/main/bench_notes/session47/arm.s47.sh s47_alpha100 100 "--alpha-lr-scale 100 --set eval_episodes=8"
