"""A burst of 50 goals in one second to a planner_node process (as deployed: its own process,
its own executor). It must solve the latest (and at most the solves the progress guarantee
lets finish), answer every request with a status, and keep serving callbacks throughout: every
refused-odometry probe sent every 20 ms while it compiles and solves is answered. (How fast they are answered is measured by bench/responsiveness.py,
not asserted here.)"""
import subprocess
import tempfile
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry

from ros_helpers import Client, final_states, flat_grid, node_env, ros_context, spinning, wait_for

DOMAIN = 67
BIN = Path(sys.executable).parent


def test_burst_of_50_goals_solves_only_the_latest_and_stays_responsive():
    # the node's console to a file: a pipe nobody reads fills up and blocks the node's logging
    log = tempfile.TemporaryFile(mode="w+")
    process = subprocess.Popen([str(BIN / "planner_node")], env=node_env(DOMAIN),
                               stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        with ros_context(DOMAIN) as context:
            client = Client(context, name="burst_client")
            with spinning(context, [client]):
                assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
                assert wait_for(lambda: client.odom_pub.get_subscription_count() > 0, 30.0)
                client.send_map(flat_grid(), wait=30.0)  # a new map: the first request compiles the NLP
                time.sleep(0.5)
                probes, stop = [], threading.Event()

                def probe():
                    while not stop.is_set():
                        frame = f"probe_{len(probes)}"  # refused at once: wrong frame
                        msg = Odometry(header=client.header(frame))
                        msg.pose.pose.orientation = Quaternion(w=1.0)
                        probes.append((frame, time.monotonic()))
                        client.odom_pub.publish(msg)
                        time.sleep(0.02)

                def all_answered():
                    finals = final_states(client.states())
                    return len(finals) == 50 and all(len(v) == 1 for v in finals.values())

                prober = threading.Thread(target=probe)
                prober.start()
                try:  # the prober stops before the context does, whatever is asserted
                    ys = np.linspace(0.3, 1.0, 50)
                    for y in ys:
                        client.send_goal(0.0, float(y), 0.0)
                        time.sleep(0.02)
                    answered = wait_for(all_answered, 120.0)
                finally:
                    stop.set()
                    prober.join()
                assert answered, final_states(client.states())
                time.sleep(0.3)
                finals = final_states(client.states())
                last = max(finals)
                assert finals[last] == ["succeeded"]
                # the rest were preempted, except solves the progress guarantee let finish
                # (max_preemptions runs in a row stopped: the next one completes)
                assert all(v in (["preempted"], ["succeeded"]) for k, v in finals.items())
                succeeded = sum(v == ["succeeded"] for v in finals.values())
                assert succeeded <= 1 + 50 // 4
                # each success published once (a status may overtake its plan: wait for it)
                assert wait_for(lambda: client.count("plan") == succeeded, 10.0)
                time.sleep(0.3)
                assert client.count("plan") == succeeded
                end = client.last("plan").points[-1].transforms[0].translation
                assert end.y == pytest.approx(ys[-1], abs=1e-6)
                with client.lock:
                    arrivals = {m.status[0].message.split("'")[1]: t
                                for m, t in zip(client.got["status"], client.arrivals["status"])
                                if "'probe_" in m.status[0].message}
                latency = [arrivals[f] - sent for f, sent in probes if f in arrivals]
            client.destroy_node()
    finally:
        process.terminate()
        process.communicate(timeout=30)
        log.close()
    assert len(latency) == len(probes)  # every probe was answered during the solves
