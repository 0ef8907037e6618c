"""The plain-Python core imports no ROS: everything outside hopper_planner/ros."""
import pkgutil
import subprocess
import sys

import hopper_planner


def test_core_modules_import_without_rclpy():
    modules = [m.name for m in pkgutil.walk_packages(hopper_planner.__path__, "hopper_planner.")
               if not m.name.startswith("hopper_planner.ros")]
    code = ("import sys\n" + "".join(f"import {m}\n" for m in modules)
            + "bad = [m for m in sys.modules if m.split('.')[0] in "
              "('rclpy', 'rcl_interfaces', 'sensor_msgs', 'geometry_msgs', 'nav_msgs')]\n"
              "assert not bad, bad\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert len(modules) > 15
