"""Shipped demonstrations (package data), read through :mod:`ganmpc_jax.demos`."""
