"""Latest-wins scheduling of planning requests on one worker thread (plain Python, no rclpy).

A new request preempts the running one (its stop flag is set; IPOPT stops at its next
iteration) and replaces any request still waiting; every request gets exactly one outcome
callback: its own result, or ``superseded`` if it never ran.
"""
from __future__ import annotations

import itertools
import logging
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Optional


@dataclass
class Request:
    """One planning request; ``stop`` is polled by the solver."""

    id: int
    payload: Any
    stop: threading.Event = field(default_factory=threading.Event)


class LatestWorker:
    """Runs ``run(request)`` for the latest submitted request only."""

    def __init__(self, run: Callable[[Request], None],
                 superseded: Callable[[Request], None], name: str = "planner-worker"):
        self._run = run
        self._superseded = superseded
        self.errors: list[BaseException] = []  # what escaped run(); the thread keeps going
        self._ids = itertools.count(1)
        self._cond = threading.Condition()
        self._pending: Optional[Request] = None
        self._current: Optional[Request] = None
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, payload: Any) -> Request:
        """Queue a request; preempts the running one and replaces a waiting one."""
        with self._cond:
            request = Request(next(self._ids), payload)
            replaced = self._pending
            self._pending = request
            if self._current is not None:
                self._current.stop.set()
            self._cond.notify()
        if replaced is not None:
            self._superseded(replaced)
        return request

    @property
    def busy(self) -> bool:
        with self._cond:
            return self._current is not None or self._pending is not None

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                request, self._pending = self._pending, None
                self._current = request
            try:
                self._run(request)
            except Exception as error:  # a bug must not silently stop all planning
                self.errors.append(error)
                logging.getLogger(__name__).exception("request %d failed", request.id)
            finally:
                with self._cond:
                    self._current = None
                    self._cond.notify_all()

    def shutdown(self, timeout: float) -> bool:
        """Stop the running solve, drop waiting work, join; True when the thread ended."""
        with self._cond:
            self._closed = True
            dropped, self._pending = self._pending, None
            if self._current is not None:
                self._current.stop.set()
            self._cond.notify_all()
        if dropped is not None:
            self._superseded(dropped)
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def wait_idle(self, timeout: float) -> bool:
        """Block until no request runs or waits (for tests)."""
        with self._cond:
            return self._cond.wait_for(lambda: self._current is None and self._pending is None,
                                       timeout)
