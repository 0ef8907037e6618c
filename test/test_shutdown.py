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


def _start(domain: int, *params: str) -> subprocess.Popen:
    args = [str(BIN / "planner_node"), "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=node_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _started(process: subprocess.Popen) -> str:
    """Read the node's output up to its start-up line (its handlers are installed by then;
    a subscription count could still be the previous process's)."""
    lines = []
    for line in process.stdout:
        lines.append(line)
        if "planning in frame" in line:
            return "".join(lines)
    raise AssertionError("planner_node ended before starting:\n" + "".join(lines))


def _stop(process: subprocess.Popen, sig: int) -> tuple[float, str]:
    """Send `sig`; (seconds until the process ended, its output). A hang fails here."""
    start = time.perf_counter()
    process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        raise AssertionError(f"still running 20 s after signal {sig}:\n{output}")
    return time.perf_counter() - start, output


def test_sigterm_and_sighup_at_any_moment_exit_within_two_seconds():
    """20 planner_node processes, each signalled once: SIGTERM inside IPOPT (at a different
    moment each time), SIGTERM during the NLP build (which cannot be interrupted: the process
    exits without it), SIGHUP and SIGTERM while idle. Each ends in <= 2 s with status 0 and
    no traceback (with rclpy's own handlers, 4 in 17 SIGTERMs mid-solve hung for 20-45 s)."""
    cases = ([("solve", signal.SIGTERM)] * 14 + [("build", signal.SIGTERM)] * 3
             + [("idle", signal.SIGHUP)] * 2 + [("idle", signal.SIGTERM)])
    outcomes = []
    with ros_context(68) as context:
        client = Client(context, name="sigterm_client")
        with spinning(context, [client]):
            for trial, (moment, sig) in enumerate(cases):
                process = _start(68, f"{SLOW[0]}:={SLOW[1]}")
                try:
                    _started(process)
                    assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
                    if moment != "idle":
                        assert wait_for(lambda: client.map_pub.get_subscription_count() > 0, 10.0)
                        client.got["status"].clear()
                        client.send_map(flat_grid(), wait=30.0)
                        client.send_goal(0.0, 0.9, 0.0)
                        assert wait_for(_solving(client), 30.0), client.states()
                        # the build takes about a second; past it the solve runs in IPOPT
                        time.sleep(0.1 if moment == "build" else 1.2 + 0.03 * trial)
                    elapsed, output = _stop(process, sig)
                finally:
                    if process.poll() is None:
                        process.kill()
                        process.communicate()
                outcomes.append((moment, sig.name, round(elapsed, 2), process.returncode,
                                 output[-600:] if "Traceback" in output else ""))
        client.destroy_node()
    bad = [o for o in outcomes if o[3] != 0 or o[4] or o[2] > 2.0]
    assert not bad, bad


def test_a_bad_parameter_exits_with_status_2_and_whole_numbers_are_accepted_for_reals():
    bad = _start(69, "robot.mass:=-1.0")
    output, _ = bad.communicate(timeout=60)
    assert bad.returncode == 2 and "robot.mass" in output and "Traceback" not in output, output
    wrong_type = _start(69, "robot.mass:=heavy")
    output, _ = wrong_type.communicate(timeout=60)
    assert wrong_type.returncode == 2 and "expected a number" in output, output
    # an integer where a float is declared: accepted as that number
    whole = _start(69, "robot.mass:=80", "robot.inertia:=[3, 3, 1]")
    try:
        with ros_context(69) as context:
            client = Client(context, name="integer_client")
            with spinning(context, [client]):
                assert wait_for(lambda: client.goal_pub.get_subscription_count() > 0, 30.0)
            client.destroy_node()
    finally:
        elapsed, output = _stop(whole, signal.SIGTERM)
    assert whole.returncode == 0 and "Traceback" not in output, output


def test_runtime_whole_numbers_for_reals_are_accepted_and_other_types_refused():
    with ros_context(65) as context:
        planner = PlannerNode(context=context)
        try:
            ok, = planner.set_parameters([Parameter("robot.mass", value=60)])
            assert ok.successful, ok.reason
            assert planner._settings.trial.robot.mass == 60.0
            refused, = planner.set_parameters([Parameter("robot.mass", value="heavy")])
            assert not refused.successful and "expected a number" in refused.reason
            assert planner._settings.trial.robot.mass == 60.0   # unchanged
            absurd, = planner.set_parameters([Parameter("robot.mass", value=1e9)])
            # refused by the descriptor's range (config/limits.yaml), before our check
            assert not absurd.successful and "out of range" in absurd.reason \
                and "Max: 1000.0" in absurd.reason, absurd.reason
            huge, = planner.set_parameters([Parameter("schedule.knots_per_phase", value=1000)])
            assert not huge.successful and "max_knots_per_phase" in huge.reason
            assert planner._settings.trial.robot.mass == 60.0
        finally:
            planner.destroy_node()


def test_cache_size_set_at_runtime_takes_effect():
    """Issue 14 (8): every runtime parameter takes effect — the compiled-NLP and terrain caches
    shrink to a new cache_size at once and stay within it."""
    from hopper_planner.task import load_task

    with ros_context(65) as context:
        planner = PlannerNode(context=context)
        try:
            for name in ("obstacle", "gap", "somersault"):
                planner._planner.compile(load_task(name))
            assert len(planner._planner._cache) == 3
            ok, = planner.set_parameters([Parameter("cache_size", value=1)])
            assert ok.successful, ok.reason
            assert planner._planner.cache_size == 1 and len(planner._planner._cache) == 1
            assert planner._terrains.size == 1
            planner._planner.compile(load_task("gap"))
            assert len(planner._planner._cache) == 1
        finally:
            planner.destroy_node()


def test_parameters_carry_units_and_ranges_and_the_formulation_is_settable():
    with ros_context(65) as context:
        planner = PlannerNode(context=context)
        try:
            mass = planner.describe_parameter("robot.mass")
            assert "[kg]" in mass.description
            assert (mass.floating_point_range[0].from_value,
                    mass.floating_point_range[0].to_value) == (0.5, 1000.0)
            assert "[s]" in planner.describe_parameter("schedule.dt_max").description
            assert planner.get_parameter("solver.linear_solver").value == "mumps"
            bad, = planner.set_parameters([Parameter("solver.linear_solver", value="ma27")])
            assert not bad.successful and "mumps" in bad.reason, bad.reason
            ok = planner.set_parameters_atomically([
                Parameter("solver.linear_solver", value="spral"),
                Parameter("formulation.clearance.samples_per_interval", value=6)])
            assert ok.successful, ok.reason
            trial = planner._settings.trial
            assert trial.solver.linear_solver == "spral"
            assert trial.formulation.clearance.samples_per_interval == 6
        finally:
            planner.destroy_node()
