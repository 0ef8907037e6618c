"""config/hopper.rviz shows what the nodes publish: every display's topic is one msg_docs
documents (a renamed topic would leave an empty display), latched topics are subscribed
transient-local (RViz started after the plan still shows it), the fixed frame is the
planning frame, and the goal tool publishes the planner's goal topic."""
from pathlib import Path

import yaml

from hopper_planner import resources

ROOT = Path(__file__).resolve().parent.parent


def _config():
    return yaml.safe_load((ROOT / "config" / "hopper.rviz").read_text())


def _documented_topics() -> str:
    return "\n".join(p.read_text() for p in (ROOT / "msg_docs").glob("*.md"))


def test_every_display_topic_is_a_documented_latched_topic():
    docs = _documented_topics()
    displays = [d for d in _config()["Visualization Manager"]["Displays"] if "Topic" in d]
    assert {d["Name"] for d in displays} >= {"Height map", "Plan markers", "Planned CoM path",
                                            "Simulated CoM path"}
    for display in displays:
        topic = display["Topic"]["Value"]
        local = topic.rsplit("/", 1)[-1]
        assert f"`~/{local}`" in docs or f"`{local}`" in docs or f"`~/{local}`," in docs, topic
        assert display["Topic"]["Durability Policy"] == "Transient Local", topic


def test_the_fixed_frame_and_the_goal_tool_match_the_planner():
    config = _config()["Visualization Manager"]
    planner = resources.load_yaml(ROOT / "config" / "planner.yaml")["planner_node"]["ros__parameters"]
    assert config["Global Options"]["Fixed Frame"] == planner["frame_id"]
    goal_tools = [t for t in config["Tools"] if t["Class"] == "rviz_default_plugins/SetGoal"]
    assert [t["Topic"]["Value"] for t in goal_tools] == ["/goal_pose"]
