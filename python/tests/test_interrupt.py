"""Ctrl-C during a long batch returns the partial result, as the program
does: a child Python runs a batch of many runs, a progress callback says
when it has started, and the test sends it SIGINT."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

CHILD = r'''
import json, sys, numpy as np, cpdip
def progress(done, total):
    print(f"progress {done} {total}", flush=True)
res = cpdip.batch("fig6", th1=np.linspace(-0.05, 0.05, 40), th2=np.linspace(-0.05, 0.05, 40),
                  duration=1000, threads=2, progress=progress)
print("result " + json.dumps({"count": res.count, "partial": res.partial, "skipped": res.skipped,
                              "len": len(res.th1_0)}), flush=True)
'''


def test_sigint_during_a_batch_returns_the_partial_result():
    # 1600 runs of 1000 s, every one balanced to the end: 1.6e9 periods, a
    # minute and more on 2 cores (the lanes take ~30 ns a period), far
    # longer than the test waits for its first progress line, so the stop
    # always comes before the end (a batch that ignored it would end
    # complete, and fail the test, minutes later)
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    try:
        deadline = time.monotonic() + 120
        line = ""
        while time.monotonic() < deadline:
            line = child.stdout.readline()
            if line.startswith("progress") or not line:
                break
        assert line.startswith("progress"), f"no progress: {line!r} {child.stderr.read()}"
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, err
    result = [l for l in out.splitlines() if l.startswith("result ")]
    assert result, out
    doc = json.loads(result[0][len("result "):])
    assert doc["partial"] is True
    assert doc["skipped"] > 0 and doc["count"] + doc["skipped"] == 1600
    assert doc["len"] == doc["count"]
    assert "stopped:" in err and "partial" in err


def test_ctrl_c_while_the_progress_callback_runs_is_the_same_partial_result():
    # a Ctrl-C that lands while Python runs the callback raises there: the
    # batch must take it as the interruption it is, not fail with it (the
    # callback raises it itself, so that the test does not hang on the race)
    import numpy as np
    import cpdip
    calls = []

    def progress(done, total):
        calls.append(done)
        raise KeyboardInterrupt

    res = cpdip.batch("fig6", th1=np.linspace(-0.05, 0.05, 40), th2=np.linspace(-0.05, 0.05, 40),
                      duration=1000, threads=2, progress=progress)
    assert res.partial is True
    assert res.skipped > 0 and res.count + res.skipped == 1600
    assert calls, "the callback ran"


def test_progress_counts_every_run_once():
    import cpdip
    calls = []
    res = cpdip.batch("fig6", th1=[-0.1, 0.0, 0.1], th2=[-0.05, 0.05], duration=1,
                      progress=lambda done, total: calls.append((done, total)))
    # the runs counted as they finish, up to all of them: the grid's 3 x 2
    assert calls and calls[-1] == (6, 6) == (res.count, 6)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    calls.clear()
    doc = cpdip.roa("fig6", ray=[0, 0.1, 0, 0, 0, 0], tolerance=0.05, horizon=2,
                    progress=lambda done, total: calls.append((done, total)))
    # a search's total is not known ahead; its runs are the ray's own count
    assert calls[-1] == (doc["ray"]["runs"], None)
    with pytest.raises(cpdip.InputError, match="progress"):
        cpdip.batch("fig6", progress="yes")
