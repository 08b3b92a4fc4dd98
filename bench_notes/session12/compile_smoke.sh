cd /tmp
A="--task pendulum --pole-mass 3 --preset smoke --terminal-value 10 --horizon 10 --ilqr-iterations 10 --no-eval --no-compile-cache"
for v in before after; do
  if [ $v = before ]; then PP=/tmp/snaps/s12; else PP=/tmp/snaps/s12b; fi
  rm -rf /tmp/s12/cm/$v
  ( time PYTHONPATH=$PP taskset -c 0 /work/main/.venv/bin/python -m ganmpc_jax.cli train $A --out /tmp/s12/cm/$v ) 2>&1 | grep -i "compiled\|initialisation\|real\|user"
done
