"""Values made once per object and kept: the last few believed models, linearizations, compiled twins."""

from __future__ import annotations

import atexit
import threading
from typing import Any, Callable

KEPT = 8
"""How many believed models (and linearizations) are kept: the last ones made."""


class Kept:
    """Values made once per object ``owner`` (and an exact ``key``), the last ``size`` kept.

    ``get(owner, key, make)`` returns the value made by ``make()`` for the same ``owner``
    (the same object, not an equal one) and ``key``, or makes it. Safe for threads: two
    threads asking at once for a value not yet kept may both make it (the same value)."""

    def __init__(self, size: int = KEPT):
        self.size = size
        self._values: dict[tuple, tuple[Any, Any]] = {}
        self._lock = threading.Lock()
        atexit.register(self.clear)  # compiled objects freed before the extension is torn down

    def clear(self) -> None:
        """Forget every kept value."""
        with self._lock:
            self._values.clear()

    def get(self, owner: Any, key: Any, make: Callable[[], Any]) -> Any:
        with self._lock:
            kept = self._values.get((id(owner), key))
        if kept is not None and kept[0] is owner:
            return kept[1]
        value = make()
        with self._lock:
            if len(self._values) >= self.size:
                self._values.pop(next(iter(self._values)))
            self._values[(id(owner), key)] = (owner, value)  # the owner kept: its id not reused
        return value
