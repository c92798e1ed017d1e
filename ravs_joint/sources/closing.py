"""The ``with`` statement of the sources that hold a device or a file open."""

from __future__ import annotations

from typing import TypeVar

_S = TypeVar("_S", bound="ClosingSource")


class ClosingSource:
    """A frame source that ``with`` closes: ``__exit__`` calls the subclass's ``close()`` (which
    must be safe to call more than once)."""

    def close(self) -> None:      # pragma: no cover - every subclass has its own
        raise NotImplementedError

    def __enter__(self: _S) -> _S:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
