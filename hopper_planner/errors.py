"""Exceptions the package raises on purpose, each carrying a message meant for a person."""


class HopperPlannerError(Exception):
    """Base class of every error the planner reports deliberately."""


class TaskError(HopperPlannerError, ValueError):
    """A task (file, dictionary or message-derived) is malformed or physically impossible.

    The message starts with the dotted key that is wrong, e.g. ``robot.mass: must be > 0``.
    """

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}" if key else reason)


class TerrainError(HopperPlannerError, ValueError):
    """A height map cannot be turned into a terrain (empty, all unknown, irregular, too large)."""


class SolveError(HopperPlannerError, RuntimeError):
    """The planner could not produce a plan it stands behind (infeasible, stopped, failed)."""


class BudgetExceeded(HopperPlannerError, RuntimeError):
    """Work stopped because its time budget ran out or it was asked to stop."""
