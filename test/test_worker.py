"""LatestWorker (plain Python): latest wins, one outcome per request, and the progress
guarantee — a stream of requests faster than a solve still finishes some of them."""
import threading
import time

from hopper_planner.ros.worker import LatestWorker


class Recorder:
    """A `run` that works `duration` s unless stopped; records how each request ended."""

    def __init__(self, duration: float):
        self.duration = duration
        self.lock = threading.Lock()
        self.outcomes: dict[int, str] = {}

    def run(self, request) -> None:
        end = time.monotonic() + self.duration
        while time.monotonic() < end:
            if request.stop.wait(0.002):
                self._record(request.id, f"stopped: {request.stopped_by}")
                return
        self._record(request.id, "finished")

    def superseded(self, request) -> None:
        self._record(request.id, "superseded")

    def _record(self, key: int, outcome: str) -> None:
        with self.lock:
            assert key not in self.outcomes, "two outcomes for one request"
            self.outcomes[key] = outcome


def _stream(max_preemptions, count=40, period=0.03, duration=0.2):
    recorder = Recorder(duration)
    worker = LatestWorker(recorder.run, recorder.superseded, max_preemptions=max_preemptions)
    requests = []
    for i in range(count):
        requests.append(worker.submit(i, why=f"request after {i}"))
        time.sleep(period)
    assert worker.wait_idle(10.0)
    assert worker.shutdown(5.0)
    return recorder.outcomes, requests


def test_without_the_guarantee_a_fast_stream_finishes_only_the_last():
    outcomes, requests = _stream(max_preemptions=None)
    assert len(outcomes) == len(requests)  # exactly one outcome each
    finished = [k for k, v in outcomes.items() if v == "finished"]
    assert finished == [requests[-1].id]
    stopped = [v for v in outcomes.values() if v.startswith("stopped")]
    assert stopped and all(v.startswith("stopped: request after") for v in stopped)


def test_with_the_guarantee_one_in_every_max_preemptions_plus_one_started_finishes():
    outcomes, requests = _stream(max_preemptions=2)
    assert len(outcomes) == len(requests)
    started = [k for k in sorted(outcomes) if outcomes[k] != "superseded"]
    finished = [k for k in started if outcomes[k] == "finished"]
    # 40 requests 0.03 s apart against 0.2 s solves: about 1.2 s of stream, so the guarantee
    # must have let solves finish before the stream ended, not only the last one
    assert len(finished) >= 2, outcomes
    run = 0
    for k in started:  # never more than 2 stopped runs in a row
        run = run + 1 if outcomes[k].startswith("stopped") else 0
        assert run <= 2, outcomes
    assert outcomes[requests[-1].id] == "finished"  # latest still wins at the end


def test_shutdown_stops_even_a_protected_run():
    recorder = Recorder(duration=30.0)
    worker = LatestWorker(recorder.run, recorder.superseded, max_preemptions=0)
    worker.submit("a")
    time.sleep(0.05)
    worker.submit("b")  # max_preemptions 0: "a" is protected and keeps running, "b" waits
    time.sleep(0.05)
    running, waiting = worker.active()
    assert running.protected and running.id == 1 and waiting.id == 2
    started = time.monotonic()
    assert worker.shutdown(5.0)
    assert time.monotonic() - started < 1.0
    assert recorder.outcomes == {1: "stopped: shutdown", 2: "superseded"}
