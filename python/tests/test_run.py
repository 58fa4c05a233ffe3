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
from conftest import run_json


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
