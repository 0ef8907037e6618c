"""Messages kept by their header stamp until the plan with that stamp needs them."""
from __future__ import annotations

import threading
import time
from typing import Any, Generic, Optional, TypeVar

Item = TypeVar("Item")
Key = tuple[int, int]  # (sec, nanosec) of a header stamp


class StampedStore(Generic[Item]):
    """The last `kept` items by stamp; get() waits a bounded time for one still to arrive
    (topics have no order between them: a plan_info or a dense plan may come after its plan)."""

    _POLL = 0.05  # s: get() also looks at `stop` this often

    def __init__(self, kept: int):
        self._kept = kept
        self._items: dict[Key, Item] = {}
        self._arrived = threading.Condition()

    def put(self, key: Key, item: Item) -> None:
        with self._arrived:
            self._items[key] = item
            while len(self._items) > self._kept:
                self._items.pop(next(iter(self._items)))
            self._arrived.notify_all()

    def get(self, key: Key, wait: float, stop: Optional[Any] = None) -> Optional[Item]:
        """The item stamped `key`, waiting up to `wait` s (less if `stop` is set); None if
        it did not come."""
        end = time.monotonic() + wait
        with self._arrived:
            while key not in self._items and not (stop is not None and stop.is_set()):
                left = end - time.monotonic()
                if left <= 0.0:
                    return None
                self._arrived.wait(min(left, self._POLL))
            return self._items.get(key)
