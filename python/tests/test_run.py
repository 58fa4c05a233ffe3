"""cpdip.run: the real-time loop from Python as `cpdip run` runs it, the
same document, its log read back by cpdip.read_log, and Ctrl-C's stop. A
wall-clock test: it asserts only what the machine guarantees (the cycles the
duration asks for, how the run ended), not latencies."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import cpdip
from conftest import program, run_json


def test_run_against_the_simulated_rig_gives_the_programs_document(tmp_path):
    log = tmp_path / "run.log"
    doc = cpdip.run("fig6", duration=0.5, log=log)
    cli = run_json("run", "--preset", "fig6", "--duration", "0.5")
    assert set(doc) == set(cli)
    assert doc["plant"] == "sim" and doc["stopped_by"] == "duration"
    # every period of the duration is accounted for: run or skipped
    assert doc["cycles"] == 500 == cli["cycles"]
    assert doc["tripped"] is False
    data = cpdip.read_log(log)
    assert data["header"]["program"].endswith("Python module")
    assert data["header"]["scenario_name"] == "fig6"
    # one record per period run (the header and the events are records too)
    assert 0 < len(data["t"]) <= doc["cycles"] and data["damaged"] is False
    assert len(data["t"]) + doc["log"]["dropped"] >= doc["executed"]
    # the sim plant gives the true state; the link stays near upright
    assert np.abs(data["th1"]).max() < 0.05


def test_bad_run_arguments_say_what_is_expected():
    with pytest.raises(cpdip.InputError, match="plant tcp://x: expected sim or udp://HOST:PORT"):
        cpdip.run("fig6", duration=0.1, plant="tcp://x")
    with pytest.raises(cpdip.InputError, match="arm sometimes"):
        cpdip.run("fig6", duration=0.1, arm="sometimes")
    with pytest.raises(cpdip.InputError, match="priority 120"):
        cpdip.run("fig6", duration=0.1, priority=120)
    with pytest.raises(cpdip.InputError, match="duration"):
        cpdip.run("fig6", duration=-1)


CHILD = r'''
import json, cpdip
print("start", flush=True)
doc = cpdip.run("fig6", duration=600, realtime=False)
print("result " + json.dumps({"stopped_by": doc["stopped_by"], "cycles": doc["cycles"]}), flush=True)
'''


def test_sigint_stops_a_run_with_its_document():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().startswith("start")
        time.sleep(1.0)  # the run is under way (600 s asked for)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, err
    line = [l for l in out.splitlines() if l.startswith("result ")][0]
    doc = json.loads(line[len("result "):])
    assert doc["stopped_by"] == "KeyboardInterrupt"
    assert 0 < doc["cycles"] < 600000


def test_a_run_in_the_background_is_tuned_through_the_same_checks(tmp_path):
    """cpdip.start: the handle's get() lists the parameters, set() takes a
    good change and refuses a bad one with its reason (InputError, nothing
    applied), stop() ends the run and result() is its document, which
    says what was tuned; the log holds the changes as the Python's."""
    log = tmp_path / "tuned.log"
    handle = cpdip.start("fig6", duration=30, log=log)
    try:
        assert handle.running
        values = handle.get()
        assert values["/cpdip/controller/x_ref"] == [0, 0, 0, 0, 0, 0]
        assert len(values["/cpdip/controller/K"]) == 6
        now = handle.set({"controller/x_ref": [0.05, 0, 0, 0, 0, 0]})
        assert now["/cpdip/controller/x_ref"][0] == 0.05
        with pytest.raises(cpdip.InputError, match=r"refused \(unstable\).*controller/K"):
            handle.set({"controller/K": [0, 0, 0, 0, 0, 0]})
        with pytest.raises(cpdip.InputError, match=r"refused \(a limit loosened\)"):
            handle.set({"limits/angle_window_rad": 3.0})
        with pytest.raises(cpdip.InputError, match="expected a number"):
            handle.set({"controller/K": "fast"})
        assert handle.get()["/cpdip/controller/K"] == values["/cpdip/controller/K"]
        time.sleep(0.5)
    finally:
        handle.stop()
    doc = handle.result()
    assert not handle.running
    assert doc["stopped_by"] == "signal"
    assert doc["tuning"]["accepted"] == 1 and doc["tuning"]["applied"] == 1
    # (the text "fast" is refused by the module before it is proposed)
    assert doc["tuning"]["refused"] == 2
    assert doc["tuning"]["parameters"]["/cpdip/controller/x_ref"][0] == 0.05
    sources = subprocess.run([program(), "log", "export", str(log),
                              "--csv", str(tmp_path / "tuned.csv")], capture_output=True, text=True)
    assert sources.returncode == 0, sources.stderr
    events = (tmp_path / "tuned.events.csv").read_text()
    assert "python,applied" in events and "python,refused,unstable" in events
