"""One context-manager base for everything that owns a socket, session, file or FDM.

STYLE: anything holding a resource has close() and is a context manager; no __del__ cleanup.
"""

from __future__ import annotations

from typing import Self


class Closing:
    """Make `with owner:` call `owner.close()` on the way out, whatever happened inside."""

    def close(self) -> None:
        """Release what the owner holds; subclasses define it and make it idempotent."""
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
