"""Experiment settings of the paper, one JSON file per task, installed as ``ganmpc_jax.configs``."""
