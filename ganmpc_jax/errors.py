"""The library's user-error types, in a module that imports nothing heavy (the CLI catches them
without importing JAX, MuJoCo or orbax)."""

__all__ = ["CheckpointError", "DemoError", "RunError", "TableError"]


class DemoError(ValueError):
    """A demonstration file is missing, corrupt or inconsistent; the message names the file."""


class CheckpointError(ValueError):
    """A checkpoint folder is missing, empty or does not match the expected state."""


class RunError(ValueError):
    """A run folder is missing, incomplete or inconsistent."""


class TableError(ValueError):
    """A table file (``<out>/<table>.json``) is corrupt, not a list of records, or holds another
    table's records; the message names the file."""
