"""The ament_python install layout, proven with colcon, and planner_node in its own process.

colcon builds the package into a temporary folder; its setup script is sourced; the package
prefix is resolved through ament_index_python and <prefix>/lib/hopper_planner/planner_node is
started, which is what `ros2 run hopper_planner planner_node` does. A client in this process then
talks to it over DDS.
"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ros_helpers import Client, flat_grid, ros_context, spinning, wait_for

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = 62
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    colcon = BIN / "colcon"
    if not colcon.exists():
        pytest.fail("colcon is not installed in the test environment (see requirements-test.txt)")
    work = tmp_path_factory.mktemp("colcon")
    result = subprocess.run(
        [str(colcon), "--log-base", str(work / "log"), "build", "--base-paths", str(ROOT),
         "--build-base", str(work / "build"), "--install-base", str(work / "install")],
        cwd=work, capture_output=True, text=True, timeout=300,
        env=dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}"))
    assert result.returncode == 0, result.stdout + result.stderr
    log = (work / "log" / "latest_build" / "logger_all.log").read_text()
    # catkin_pkg silently demotes a package whose package.xml it rejects to plain Python
    assert "with type 'ros.ament_python' and name 'hopper_planner'" in log
    env = subprocess.run(["bash", "-c", f"source {work}/install/setup.bash && env -0"],
                         capture_output=True, timeout=60, check=True,
                         env=dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}")).stdout
    sourced = dict(item.split("=", 1) for item in env.decode().split("\0") if "=" in item)
    return work, sourced


def package_prefix(env: dict) -> str:
    """What `ros2 run` does first: ask the ament index where the package is installed."""
    return subprocess.run(
        [sys.executable, "-c", "from ament_index_python.packages import get_package_prefix;"
         "print(get_package_prefix('hopper_planner'))"],
        env=env, capture_output=True, text=True, check=True).stdout.strip()


def test_install_space_has_the_ament_layout(install):
    work, env = install
    prefix = package_prefix(env)
    assert Path(prefix) == work / "install" / "hopper_planner"
    share = Path(prefix) / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "hopper_planner").is_file()
    assert (share / "hopper_planner" / "package.xml").is_file()
    for name in ("defaults.yaml", "planner.yaml", "limits.yaml", "hopper.rviz",
                 "tasks/obstacle.yaml", "tasks/gap.yaml", "tasks/somersault.yaml"):
        assert (share / "hopper_planner" / "config" / name).is_file(), name
    for script in ("planner_node", "simulator_node"):
        assert os.access(Path(prefix) / "lib" / "hopper_planner" / script, os.X_OK)


def test_installed_planner_node_answers_over_dds(install):
    work, env = install
    prefix = package_prefix(env)
    process = subprocess.Popen([str(Path(prefix) / "lib" / "hopper_planner" / "planner_node")],
                               env=dict(env, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED="1",
                                        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, cwd=work)
    try:
        with ros_context(DOMAIN) as context:
            client = Client(context, name="cross_process_client")
            with spinning(context, [client]):
                assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
                assert wait_for(lambda: client.map_pub.get_subscription_count() > 0, 10.0)
                client.send_map(flat_grid(), wait=30.0)
                client.send_goal(0.0, 0.4, 0.0)
                done = wait_for(lambda: any(s.get("state") in ("succeeded", "failed")
                                            for s in client.states()), 120.0)
                assert done, client.states()
                assert client.states()[-1]["state"] == "succeeded", client.got["status"][-1]
                assert wait_for(lambda: client.count("plan") == 1, 10.0)
                end = client.last("plan").points[-1].transforms[0].translation
                assert abs(end.y - 0.4) < 1e-6 and abs(end.z - 1.1) < 1e-6
            client.destroy_node()
        # the README's client example, as a user runs it against this node
        example = subprocess.run([sys.executable, str(ROOT / "examples" / "client.py")],
                                 env=dict(env, ROS_DOMAIN_ID=str(DOMAIN),
                                          ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"),
                                 capture_output=True, text=True, timeout=180)
        assert example.returncode == 0, example.stdout + example.stderr
        assert "ends at (0.000, 1.000, 1.400)" in example.stdout  # on the 0.3 m step, + h_b
    finally:
        process.send_signal(signal.SIGINT)
        try:
            output, _ = process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            output, _ = process.communicate()
            pytest.fail("planner_node did not stop on SIGINT:\n" + output)
    assert process.returncode == 0, output
    assert "Traceback" not in output, output
    assert "planning in frame 'map'" in output
    assert f"config {work / 'install' / 'hopper_planner' / 'share'}" in output  # the installed copy
