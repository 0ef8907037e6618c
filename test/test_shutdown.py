"""Shutdown during a solve ends the worker cleanly: node destruction in-process, and Ctrl-C
(SIGINT) to a planner_node process."""
import signal
import subprocess
import sys
import time
from pathlib import Path

from rclpy.parameter import Parameter

from hopper_planner.ros.planner_node import PlannerNode
from ros_helpers import Client, node_env, flat_grid, ros_context, spinning, wait_for

BIN = Path(sys.executable).parent
# with force gains capped at 0.1 (0.4 m g of normal force) the robot cannot carry its weight:
# IPOPT iterates for over a second before it reports infeasibility, a solve to interrupt
SLOW = ("robot.force_gain_max", 0.1)


def _solving(client):
    return lambda: any(s["state"] == "solving" for s in client.states())


def test_destroying_the_node_during_a_solve_stops_the_worker():
    """What main() does on Ctrl-C: the executor stops, then the node is destroyed, which must
    stop the solve running on the worker thread and join it promptly."""
    with ros_context(65) as context:
        planner = PlannerNode(context=context, parameter_overrides=[Parameter(SLOW[0], value=SLOW[1])])
        client = Client(context)
        with spinning(context, [client]):
            with spinning(context, [planner], threads=1):
                client.send_map(flat_grid(), wait=30.0)
                assert wait_for(lambda: planner._grid is not None, 10.0)
                client.send_goal(0.0, 0.9, 0.0)
                assert wait_for(_solving(client), 30.0)
                time.sleep(1.2)  # past the NLP build, inside IPOPT
            assert planner.worker.busy
            planner.destroy_node()
        assert not planner.worker._thread.is_alive()  # joined: the solve was stopped
        client.destroy_node()


def test_sigint_during_a_solve_exits_cleanly():
    env = node_env(66)
    process = subprocess.Popen([str(BIN / "planner_node"), "--ros-args", "-p",
                                f"{SLOW[0]}:={SLOW[1]}"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    try:
        with ros_context(66) as context:
            client = Client(context, name="sigint_client")
            with spinning(context, [client]):
                assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
                assert wait_for(lambda: client.map_pub.get_subscription_count() > 0, 10.0)
                client.send_map(flat_grid(), wait=30.0)
                client.send_goal(0.0, 0.9, 0.0)
                assert wait_for(_solving(client), 30.0), client.states()
                time.sleep(1.2)
                process.send_signal(signal.SIGINT)
                output, _ = process.communicate(timeout=30)  # a hang fails here
            client.destroy_node()
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, output
    assert "Traceback" not in output, output
