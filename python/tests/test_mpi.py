"""roa, montecarlo and tune from Python under Open MPI's mpirun: the runs
split over 2 ranks, every rank the same answer, and that answer the one
process's (as tests/mpi/same_answer.sh shows for the program)."""

import json
import os
import shutil
import subprocess
import sys

import pytest

import cpdip

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(not cpdip._cpdip.mpi_built or MPIRUN is None,
                                reason="the module was built without MPI, or no mpirun")

CHILD = r'''
import json, cpdip
answers = {
    "ray": cpdip.roa("fig3", ideal=True, ray=[0, -0.3, 0.5, 0, 0, 0], horizon=3, tolerance=0.01),
    "plane": cpdip.roa("fig6", plane=("th1", "th2"), range=((-0.2, 0.2), (-0.1, 0.1)),
                       grid=(9, 5), horizon=3),
    "montecarlo": cpdip.montecarlo("fig6", samples=24, uncertainty={"cart.mass": 0.3,
                                   "link2.com": 0.2}, horizon=3, seed=5),
    "tune": cpdip.tune("fig6", budget=3, rays=[[0, -0.3, 0.5, 0, 0, 0]], horizon=3, tolerance=0.05),
}
# one file per rank (the ranks' stdout interleave)
import os, sys
c = cpdip.cluster()
with open(os.path.join(sys.argv[1], f"answer.{c['size']}.{c['rank']}.json"), "w") as f:
    json.dump({"cluster": c, "answers": answers}, f, sort_keys=True,
              default=lambda a: a.tolist())  # (roa's plane: numpy arrays)
'''


def test_two_ranks_give_the_answer_of_one_process(tmp_path):
    one = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path)], capture_output=True,
                         text=True, timeout=600, check=True)
    flags = ["--oversubscribe", "-np", "2"]
    if os.geteuid() == 0:
        flags.append("--allow-run-as-root")  # as root (CI), Open MPI wants to be told
    env = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none")
    two = subprocess.run([MPIRUN, *flags, sys.executable, "-c", CHILD, str(tmp_path)],
                         capture_output=True, text=True, timeout=600, env=env)
    assert two.returncode == 0, two.stderr[-3000:]
    read = lambda name: json.loads((tmp_path / name).read_text())
    alone = [read("answer.1.0.json")]
    ranks = [read("answer.2.0.json"), read("answer.2.1.json")]
    assert alone[0]["cluster"] == {"rank": 0, "size": 1, "mpi": False}
    assert sorted(r["cluster"]["rank"] for r in ranks) == [0, 1]
    assert all(r["cluster"]["size"] == 2 and r["cluster"]["mpi"] for r in ranks)
    for r in ranks:
        assert r["answers"] == alone[0]["answers"]
