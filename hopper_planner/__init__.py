"""hopper_planner: dynamic maneuvers of a 3D one-leg hopper as one NLP (discrete variational
mechanics, CasADi + IPOPT). The core imports no ROS; ROS lives in ``hopper_planner.ros``."""
from hopper_planner.plan import Plan, load_plan
from hopper_planner.planner import Planner, plan
from hopper_planner.task import Task, load_task, task_from_dict
from hopper_planner.validation import Verdict, validate

__all__ = ["Plan", "Planner", "Task", "Verdict", "load_plan", "load_task", "plan",
           "task_from_dict", "validate"]
