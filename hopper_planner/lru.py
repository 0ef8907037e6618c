"""A small thread-safe least-recently-used cache (compiled NLPs, terrains of map windows)."""
from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Callable, Generic, Hashable, TypeVar

V = TypeVar("V")


class LruCache(Generic[V]):
    """At most `size` values; the least recently used goes first. `get_or_make` builds a
    missing value outside the lock (builds take seconds; a resize may come from another
    thread meanwhile)."""

    def __init__(self, size: int):
        self.size = size
        self._items: "OrderedDict[Hashable, V]" = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._items)

    def resize(self, size: int) -> None:
        """Keep at most `size` values from now on (the oldest go first)."""
        with self._lock:
            self.size = size
            self._trim()

    def _trim(self) -> None:
        while len(self._items) > self.size:
            self._items.popitem(last=False)

    def get_or_make(self, key: Hashable, make: Callable[[], V]) -> tuple[V, bool]:
        """(value, whether it was made now)."""
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key], False
        value = make()
        with self._lock:
            self._items[key] = value
            self._trim()
        return value, True
