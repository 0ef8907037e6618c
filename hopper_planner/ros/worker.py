"""Latest-wins scheduling of planning requests on one worker thread (plain Python, no rclpy).

A new request preempts the running one (its stop flag is set; IPOPT stops at its next
iteration) and replaces any request still waiting; every request gets exactly one outcome
callback: its own result, or ``superseded`` if it never ran.

Progress guarantee: after ``max_preemptions`` runs in a row were stopped by newer requests, the
running one is no longer stopped: it finishes, and the newest request waits for it (still
latest-wins among the waiting). A stream of requests faster than a solve therefore finishes at
least one in every ``max_preemptions + 1`` that start, instead of none.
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
    stopped_by: str = ""      # why stop was set (the newer request's reason), for the status
    protected: bool = False   # the progress guarantee keeps it running; set before it starts


class LatestWorker:
    """Runs ``run(request)`` for the latest submitted request only."""

    def __init__(self, run: Callable[[Request], None],
                 superseded: Callable[[Request], None], name: str = "planner-worker",
                 max_preemptions: Optional[int] = None):
        self._run = run
        self.max_preemptions = max_preemptions  # None: every run may be preempted
        self._stopped_in_row = 0
        self._superseded = superseded
        self.errors: list[BaseException] = []  # what escaped run(); the thread keeps going
        self._ids = itertools.count(1)
        self._cond = threading.Condition()
        self._pending: Optional[Request] = None
        self._current: Optional[Request] = None
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, payload: Any, why: str = "a newer request") -> Request:
        """Queue a request; preempts the running one (unless the progress guarantee protects
        it) and replaces a waiting one. `why` is recorded on the request it stops."""
        with self._cond:
            request = Request(next(self._ids), payload)
            replaced = self._pending
            self._pending = request
            running = self._current
            if running is not None and not running.protected and not running.stop.is_set():
                running.stopped_by = why
                running.stop.set()
            self._cond.notify()
        if replaced is not None:
            self._superseded(replaced)
        return request

    def active(self) -> tuple[Optional[Request], Optional[Request]]:
        """(running, waiting) requests, either None."""
        with self._cond:
            return self._current, self._pending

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
                request.protected = (self.max_preemptions is not None
                                     and self._stopped_in_row >= self.max_preemptions)
                self._current = request
            try:
                self._run(request)
            except Exception as error:  # a bug must not silently stop all planning
                self.errors.append(error)
                logging.getLogger(__name__).exception("request %d failed", request.id)
            finally:
                with self._cond:
                    self._current = None
                    self._stopped_in_row = self._stopped_in_row + 1 if request.stop.is_set() else 0
                    self._cond.notify_all()

    def cancel(self, why: str) -> None:
        """Stop the running request (the progress guarantee does not hold against it) and
        drop the waiting one; the thread stays for later requests (a lifecycle deactivate)."""
        with self._cond:
            dropped, self._pending = self._pending, None
            if self._current is not None and not self._current.stop.is_set():
                self._current.stopped_by = why
                self._current.stop.set()
        if dropped is not None:
            self._superseded(dropped)

    def shutdown(self, timeout: float) -> bool:
        """Stop the running solve, drop waiting work, join; True when the thread ended."""
        with self._cond:
            self._closed = True
            dropped, self._pending = self._pending, None
            if self._current is not None:  # shutting down overrides the progress guarantee
                self._current.stopped_by = "shutdown"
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
