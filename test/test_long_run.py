"""A long run: planner_node and simulator_node in their own processes serve 100 consecutive
plans; each plan is validated by the simulator; threads, open files and resident memory of
both processes are measured at the start and the end."""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from hopper_planner.ros import conversions as conv
from ros_helpers import Client, node_env, flat_grid, ros_context, spinning, wait_for

DOMAIN = 64
PLANS = 100
BIN = Path(sys.executable).parent


def usage(pid: int) -> dict[str, int]:
    status = Path(f"/proc/{pid}/status").read_text()
    rss_kb = int(next(line for line in status.splitlines() if line.startswith("VmRSS")).split()[1])
    return {"rss_mb": rss_kb // 1024, "threads": len(os.listdir(f"/proc/{pid}/task")),
            "fds": len(os.listdir(f"/proc/{pid}/fd"))}


@pytest.fixture(scope="module")
def processes():
    env = node_env(DOMAIN)
    procs = {name: subprocess.Popen([str(BIN / name)], env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
             for name in ("planner_node", "simulator_node")}
    yield procs
    for proc in procs.values():
        proc.send_signal(signal.SIGINT)
    for name, proc in procs.items():
        try:
            out, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
        assert proc.returncode == 0, f"{name} exited {proc.returncode}:\n{out}"
        assert "Traceback" not in out, out


def test_hundred_plans_without_leaks(processes):
    goals = [(0.0, y) for y in (0.5, 0.9, 1.2, 0.7)]
    with ros_context(DOMAIN) as context:
        client = Client(context, name="long_run_client", keep=3)
        with spinning(context, [client]):
            assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
            assert wait_for(lambda: client.map_pub.get_subscription_count() >= 2, 30.0)
            client.send_map(flat_grid(), wait=30.0)
            samples = {}
            for i in range(PLANS):
                if i == 5:  # after warm-up: every structure compiled, caches filled
                    samples["start"] = {n: usage(p.pid) for n, p in processes.items()}
                plans, verdicts = client.count("plan"), client.count("verdict")
                client.send_goal(*goals[i % len(goals)], 0.0)
                assert wait_for(lambda: client.count("plan") == plans + 1, 60.0), (i, client.states()[-3:])
                assert wait_for(lambda: client.count("verdict") == verdicts + 1, 60.0), i
                plan, verdict = client.last("plan"), client.last("verdict")
                assert verdict.header.stamp == plan.header.stamp  # this very plan was judged
                values = conv.status_values(verdict)
                assert values["feasible"] == "True", (i, values)
            samples["end"] = {n: usage(p.pid) for n, p in processes.items()}
        client.destroy_node()
    print()
    for name in processes:
        s, e = samples["start"][name], samples["end"][name]
        print(f"{name}: RSS {s['rss_mb']} -> {e['rss_mb']} MB, threads {s['threads']} -> "
              f"{e['threads']}, open files {s['fds']} -> {e['fds']} over plans 6..{PLANS}")
        assert e["threads"] == s["threads"]
        assert e["fds"] <= s["fds"] + 2
        assert e["rss_mb"] - s["rss_mb"] < 40
