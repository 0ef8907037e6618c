"""How long a piece of work may run: a deadline and a stop flag, checked where the work can
stop cleanly (the re-integration's right-hand side, the formulation's constraint families and
derivative blocks)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Optional

from hopper_planner.errors import BudgetExceeded


@dataclass(frozen=True)
class Budget:
    """Work may run until `deadline` (a time.perf_counter() value) and while `stop` (anything
    with is_set()) is not set; :meth:`check` raises BudgetExceeded otherwise."""

    deadline: Optional[float] = None
    stop: Any = None

    def check(self) -> None:
        if self.stop is not None and self.stop.is_set():
            raise BudgetExceeded("stopped")
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded("time budget exceeded")
