"""planner_node --lifecycle: the managed node's transitions do what a lifecycle manager (Nav2's)
expects, driven through the lifecycle services as such a manager does; in this process, on its
own ROS domain."""
import time

import pytest

from hopper_planner.ros.planner_node import LifecyclePlannerNode, main
from ros_helpers import Client, ros_context, spinning, wait_for

DOMAIN = 72
TIMEOUT = 90.0
PLAN = "/planner_node/plan"


class Manager:
    """What a lifecycle manager does: call ~/change_state and ~/get_state."""

    def __init__(self, client):
        from lifecycle_msgs.srv import ChangeState, GetState
        self._change = client.create_client(ChangeState, "/planner_node/change_state")
        self._get = client.create_client(GetState, "/planner_node/get_state")
        assert self._change.wait_for_service(10.0) and self._get.wait_for_service(10.0)

    def change(self, transition_id: int) -> bool:
        from lifecycle_msgs.srv import ChangeState
        request = ChangeState.Request()
        request.transition.id = transition_id
        return self._call(self._change, request).success

    def state(self) -> str:
        from lifecycle_msgs.srv import GetState
        return self._call(self._get, GetState.Request()).current_state.label

    @staticmethod
    def _call(client, request):
        future = client.call_async(request)
        assert wait_for(future.done, 30.0)
        return future.result()


@pytest.fixture(scope="module")
def managed():
    with ros_context(DOMAIN) as context:
        node = LifecyclePlannerNode(context=context)
        client = Client(context)
        with spinning(context, [node, client]):
            yield node, client, Manager(client)
        for n in (node, client):
            n.destroy_node()


def test_unconfigured_it_has_only_parameters_and_ignores_nothing_it_cannot_hear(managed):
    node, client, manager = managed
    assert manager.state() == "unconfigured"
    time.sleep(0.5)
    assert client.count_publishers(PLAN) == 0 and client.count_subscribers("/goal_pose") == 0
    assert node.get_parameter("robot.mass").value == 80.0  # parameters exist (configurable)


def test_configure_makes_the_interfaces_but_inactive_it_takes_no_goal(managed):
    from lifecycle_msgs.msg import Transition
    node, client, manager = managed
    from rclpy.parameter import Parameter
    # a parameter set while unconfigured is what configure builds with
    assert node.set_parameters([Parameter("markers.snapshots", value=4)])[0].successful
    assert manager.change(Transition.TRANSITION_CONFIGURE) and manager.state() == "inactive"
    assert wait_for(lambda: client.count_publishers(PLAN) == 1, 10.0)
    assert wait_for(lambda: client.count_subscribers("/goal_pose") == 1, 10.0)
    client.send_goal(0.0, 0.9, 0.0)
    time.sleep(1.0)
    assert client.states() == [] and client.count("plan") == 0


def test_active_it_plans_and_deactivate_stops_the_running_solve_with_a_final_status(managed):
    from lifecycle_msgs.msg import Transition
    node, client, manager = managed
    assert manager.change(Transition.TRANSITION_ACTIVATE) and manager.state() == "active"
    client.send_goal(0.0, 0.9, 0.0)
    assert wait_for(lambda: client.count("plan") == 1 and client.count("markers") == 1,
                    TIMEOUT), client.states()
    bodies = [m for m in client.last("markers").markers if m.ns == "body"]
    assert len(bodies) == 4  # markers.snapshots set before configure
    client.send_goal(0.0, 0.6, 0.0)
    assert wait_for(lambda: client.states()[-1]["state"] == "solving", 30.0)
    assert manager.change(Transition.TRANSITION_DEACTIVATE) and manager.state() == "inactive"
    final = client.states()[-1]
    assert final["state"] == "preempted" and final["goal_stamp"] == client.states()[-2]["goal_stamp"]
    statuses = len(client.states())
    client.send_goal(0.0, 0.5, 0.0)
    time.sleep(1.0)
    assert len(client.states()) == statuses and client.count("plan") == 1


def test_cleanup_drops_the_interfaces_and_shutdown_ends_it(managed):
    from lifecycle_msgs.msg import Transition
    node, client, manager = managed
    assert manager.change(Transition.TRANSITION_CLEANUP) and manager.state() == "unconfigured"
    assert wait_for(lambda: client.count_publishers(PLAN) == 0, 10.0)
    assert not node._configured and node._pubs == {}
    # configure again: a fresh planner
    assert manager.change(Transition.TRANSITION_CONFIGURE) and manager.state() == "inactive"
    assert manager.change(Transition.TRANSITION_INACTIVE_SHUTDOWN)
    assert manager.state() == "finalized"
    assert wait_for(lambda: client.count_publishers(PLAN) == 0, 10.0)


def test_the_lifecycle_flag_picks_the_managed_node(monkeypatch):
    chosen = {}
    monkeypatch.setattr("hopper_planner.ros.common.run_node",
                        lambda cls, argv: chosen.update(cls=cls, argv=argv))
    main(["planner_node", "--lifecycle", "--ros-args", "-p", "robot.mass:=70.0"])
    assert chosen["cls"] is LifecyclePlannerNode and "--lifecycle" not in chosen["argv"]
    main(["planner_node"])
    assert chosen["cls"].__name__ == "PlannerNode"
