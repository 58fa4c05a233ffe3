"""What the module's tests share: the program beside the module (CPDIP_CLI,
set by CTest), run with --json, so that the module's numbers can be checked
against the program's for the same inputs."""

import json
import os
import subprocess

import pytest


def program():
    path = os.environ.get("CPDIP_CLI")
    if not path:
        pytest.skip("CPDIP_CLI (the cpdip program) is not set: run through CTest")
    return path


def run_json(*args, timeout=300):
    """`cpdip ARGS --json`'s document."""
    out = subprocess.run([program(), *args, "--json"], capture_output=True, text=True,
                         timeout=timeout, check=True)
    return json.loads(out.stdout)


def run_fails(*args, timeout=300):
    """(exit code, stderr) of a command that must fail."""
    out = subprocess.run([program(), *args], capture_output=True, text=True, timeout=timeout)
    assert out.returncode != 0, f"cpdip {' '.join(args)} succeeded"
    return out.returncode, out.stderr


@pytest.fixture
def cli():
    return program()
