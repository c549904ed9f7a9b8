"""What a model store refuses: `StoreError`, a ValueError the store raises
for a store it cannot use as given (a damaged or foreign file or database, a
path it cannot write, a write the schema forbids) and for data it will not
keep, always naming the store. The command line catches this class, not
every ValueError, so that a bug elsewhere is a bug and not "bad input"."""

from __future__ import annotations


class StoreError(ValueError):
    """A store that cannot be used as given, named in the message."""
