"""rosbag2 MCAP recordings: planner_node with record_dir (both nodes in this process, their own
ROS domain) and the recorder itself, read back with `mcap` / `mcap-ros2-support` — a reader
independent of the writer (`rosbags`)."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from hopper_planner.errors import HopperPlannerError
from hopper_planner.ros import conversions as conv
from hopper_planner.ros import recording
from ros_helpers import Client, flat_grid, ros_context, spinning, wait_for

DOMAIN = 73
TIMEOUT = 90.0
PLAN_TOPICS = {
    "/planner_node/plan": "trajectory_msgs/msg/MultiDOFJointTrajectory",
    "/planner_node/plan_dense": "trajectory_msgs/msg/MultiDOFJointTrajectory",
    "/planner_node/contact_forces": "trajectory_msgs/msg/JointTrajectory",
    "/planner_node/com_path": "nav_msgs/msg/Path",
    "/planner_node/foot_path": "nav_msgs/msg/Path",
    "/planner_node/markers": "visualization_msgs/msg/MarkerArray",
    "/planner_node/plan_info": "diagnostic_msgs/msg/DiagnosticArray",
}


def _read(bag: Path):
    """{topic: [(schema name, log time ns, decoded message)]} by the independent reader."""
    from mcap_ros2.reader import read_ros2_messages

    (mcap_file,) = bag.glob("*.mcap")
    out: dict[str, list] = {}
    for m in read_ros2_messages(str(mcap_file)):
        out.setdefault(m.channel.topic, []).append((m.schema.name, m.log_time_ns, m.ros_msg))
    return out


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """One goal planned by a recording planner_node and judged by the simulator; the bag is
    closed when the nodes are destroyed, then read back."""
    from hopper_planner.ros.planner_node import PlannerNode
    from hopper_planner.ros.simulator_node import SimulatorNode

    folder = tmp_path_factory.mktemp("bags")
    with ros_context(DOMAIN) as context:
        from rclpy.parameter import Parameter
        planner = PlannerNode(context=context, parameter_overrides=[
            Parameter("record_dir", value=str(folder))])
        simulator = SimulatorNode(context=context)
        client = Client(context)
        with spinning(context, [planner, simulator, client]):
            client.send_map(flat_grid(), wait=30.0)
            client.send_goal(0.0, 0.4, 0.0)
            assert wait_for(lambda: client.count("verdict") > 0, TIMEOUT), client.states()
            verdict = client.last("verdict")
            assert wait_for(lambda: planner._recorder.counts.get("/simulator_node/verdict", 0) > 0,
                            10.0)
            sent = {"plan": client.last("plan"), "dense": client.last("dense"),
                    "verdict": verdict, "states": client.states()}
        for node in (planner, simulator, client):
            node.destroy_node()
    (bag,) = folder.iterdir()
    return bag, sent


def test_the_bag_holds_every_plan_topic_with_its_type_and_the_plans_stamp(recorded):
    bag, sent = recorded
    topics = _read(bag)
    stamp = conv.stamp_key(sent["plan"].header.stamp)
    for topic, kind in PLAN_TOPICS.items():
        assert topic in topics, sorted(topics)
        names = {name for name, _, _ in topics[topic]}
        assert names == {kind}, (topic, names)
        assert len(topics[topic]) == 1, topic  # one goal, one plan
        msg = topics[topic][0][2]
        header = msg.markers[0].header if topic.endswith("markers") else msg.header
        assert conv.stamp_key(header.stamp) == stamp
    plan = topics["/planner_node/plan"][0][2]
    assert len(plan.points) == len(sent["plan"].points)
    a = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y,
                   p.transforms[0].translation.z] for p in plan.points])
    b = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y,
                   p.transforms[0].translation.z] for p in sent["plan"].points])
    assert np.array_equal(a, b)
    assert len(topics["/planner_node/plan_dense"][0][2].points) == len(sent["dense"].points)


def test_the_bag_holds_inputs_statuses_and_the_verdict_in_log_time_order(recorded):
    bag, sent = recorded
    topics = _read(bag)
    assert topics["/goal_pose"][0][0] == "geometry_msgs/msg/PoseStamped"
    assert topics["/height_map"][0][0] == "sensor_msgs/msg/PointCloud2"
    states = [conv.status_values(m)["state"] for _, _, m in topics["/planner_node/status"]]
    assert "accepted" in states and states[-1] == "succeeded", states
    (_, _, verdict), = topics["/simulator_node/verdict"]
    assert conv.stamp_key(verdict.header.stamp) == conv.stamp_key(sent["plan"].header.stamp)
    assert verdict.status[0].message == sent["verdict"].status[0].message
    goal_t = topics["/goal_pose"][0][1]
    plan_t = topics["/planner_node/plan"][0][1]
    verdict_t = topics["/simulator_node/verdict"][0][1]
    assert goal_t < plan_t < verdict_t


def test_the_bag_metadata_is_rosbag2_mcap_with_counts_and_latched_qos(recorded):
    bag, _ = recorded
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == recording.BAG_VERSION
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics["/planner_node/plan"]["message_count"] == 1
    assert topics["/planner_node/plan"]["topic_metadata"]["type"] == PLAN_TOPICS["/planner_node/plan"]
    assert "transient_local" in str(topics["/planner_node/plan"]["topic_metadata"]["offered_qos_profiles"]).lower()
    assert meta["message_count"] == sum(t["message_count"] for t in topics.values())


def test_a_bag_that_cannot_be_written_is_refused_at_once(tmp_path):
    (tmp_path / "taken").mkdir()
    with pytest.raises(HopperPlannerError, match="cannot record a bag"):
        recording.BagRecorder(tmp_path / "taken")
    (tmp_path / "file").write_text("x")
    with pytest.raises(HopperPlannerError, match="cannot record a bag"):
        recording.BagRecorder(tmp_path / "file" / "bag")


def test_new_bag_paths_never_collide(tmp_path):
    first = recording.new_bag_path(tmp_path, "p")
    first.mkdir()
    second = recording.new_bag_path(tmp_path, "p")
    assert second != first and not second.exists() and second.name.startswith(first.name)


def test_hopper_plan_bag_records_what_the_node_publishes_and_the_verdict(tmp_path):
    import subprocess
    import sys

    bag = tmp_path / "run1"
    hopper_plan = Path(sys.executable).parent / "hopper-plan"
    result = subprocess.run([str(hopper_plan), "obstacle", "--validate", "--bag", str(bag)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    topics = _read(bag)
    assert set(PLAN_TOPICS) | {"/planner_node/status", "/simulator_node/verdict"} == set(topics)
    for topic, kind in PLAN_TOPICS.items():
        assert [name for name, _, _ in topics[topic]] == [kind]
    plan = topics["/planner_node/plan"][0][2]
    dense_plan = topics["/planner_node/plan_dense"][0][2]
    end = conv.seconds(plan.points[-1].time_from_start)
    assert len(dense_plan.points) == int(np.ceil(end * 100.0 - 1e-9)) + 1  # dense.rate 100 Hz
    verdict = conv.status_values(topics["/simulator_node/verdict"][0][2])
    assert verdict["feasible"] == "True" and verdict["check.friction_cone"].startswith("ok")
    again = subprocess.run([str(hopper_plan), "obstacle", "--bag", str(bag)],
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 2 and "exists already" in again.stderr
    assert "Traceback" not in again.stderr and "solver" not in again.stdout
