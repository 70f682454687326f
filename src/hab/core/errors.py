"""The base of errors a user can act on: the `hab` command prints their message, without a traceback.

Each message names the file, key, value or folder that is wrong and what to do about it.
"""

from __future__ import annotations


class HabError(Exception):
    """An error in the inputs or the state of the results that the message explains."""


class ConfigError(ValueError):
    """A configuration that does not match the schema or is inconsistent (the message names the key)."""
