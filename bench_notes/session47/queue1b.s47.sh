#!/bin/bash
# session 47, core 1: after queue1.s47.sh (pid $1), five discriminator steps an iteration (GAN-MPC
# M2 F1 B0, training seeds 100-102, 8 episodes a seed): the dose after 200 (paper settings) and 20.
while kill -0 "$1" 2>/dev/null; do sleep 30; done
bash /work/main/bench_notes/session47/arm.s47.sh s47_disc5 100 "--set eval_episodes=8,disc_steps=5"
