"""The base of errors a user can act on: the `hab` command prints their message, without a traceback.

Each message names the file, key, value or folder that is wrong and what to do about it.

The hierarchy is deliberate:

- `HabError`: inputs or results in a state the message explains;
- `DataError` (a `HabError` and a `ValueError`): a file or response whose content is wrong
  (the message names the file and the row, field or ascent). Its kinds live beside their
  readers: `hab.sources.soundings.SoundingError` (content that is not a valid ascent or page,
  `ServiceFormatError` beneath it) and `hab.sources.qc.RejectedAscent` (a valid ascent that
  cannot be used, with a reason key). They are siblings, never parent and child, so an
  ``except SoundingError`` does not swallow a rejection, and a caller that handles both names
  both;
- `ConfigError` (a `ValueError`): a configuration that does not match the schema.
"""

from __future__ import annotations


class HabError(Exception):
    """An error in the inputs or the state of the results that the message explains."""


class DataError(HabError, ValueError):
    """The content of a data file or response is wrong (the message names the file and where in it)."""


class ConfigError(ValueError):
    """A configuration that does not match the schema or is inconsistent (the message names the key)."""
