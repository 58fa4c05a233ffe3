"""The module's numbers equal the program's JSON for the same inputs: both
fronts call the same library functions on the same doubles, and the
program's JSON prints each double in its shortest form that reads back to the
same double (nlohmann-json), so equality is exact, not within a tolerance."""

import csv
import os

import numpy as np
import pytest

import cpdip
from conftest import run_json

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RIGS = [None, os.path.join(REPO, "rigs", "identified.toml"), os.path.join(REPO, "rigs", "swingup.toml")]
EQUILIBRIA = ["upright", "down", "up-down", "down-up"]


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("eq", EQUILIBRIA)
def test_linearize_equals_the_program(rig, eq):
    args = ["linearize", "--equilibrium", eq] + (["--params", rig] if rig else [])
    doc = run_json(*args)
    A, B = cpdip.Model(rig).linearize(eq)
    assert A.shape == (6, 6) and B.shape == (6, 1)
    np.testing.assert_array_equal(A, np.array(doc["A"]))
    np.testing.assert_array_equal(B[:, 0], np.array(doc["B"]))


def test_dynamics_equals_the_program():
    x = [0.01, 0.2, -0.3, 0.4, -0.5, 0.6]
    doc = run_json("dynamics", "--state", ",".join(map(str, x)), "--force", "1.5")
    model = cpdip.Model()
    np.testing.assert_array_equal(model.derivative(x, 1.5), np.array(doc["xdot"]))
    assert model.energy(x) == doc["energy"]


@pytest.mark.parametrize("args,kwargs", [
    ([], {}),
    (["--discrete"], {"discrete": True}),
    (["--model", "paper-circuit"], {"model": "paper-circuit"}),
    (["--bryson", "0.1,0.05,0.02,inf,1,1"], {"bryson": [0.1, 0.05, 0.02, float("inf"), 1, 1]}),
    (["--gain", "30,-200,-700,35,-60,-40"], {"gain": [30, -200, -700, 35, -60, -40]}),
])
def test_design_equals_the_program(args, kwargs):
    assert cpdip.design(**kwargs) == run_json("lqr", *args)


def test_lqr_gives_the_programs_gain():
    doc = run_json("lqr")
    A, B = cpdip.Model().linearize("upright")
    K, P = cpdip.lqr(A, B, np.diag([10, 100, 2500, 0, 0.1, 0.1]), 0.01)
    np.testing.assert_array_equal(K[0], np.array(doc["K"]))
    np.testing.assert_array_equal(P, np.array(doc["P"]))


@pytest.mark.parametrize("preset", ["fig3", "fig6", "fig7", "fig8"])
def test_a_presets_trajectory_equals_the_programs_sample_by_sample(preset, tmp_path):
    doc = run_json("simulate", "--preset", preset, "--out", str(tmp_path))
    run = cpdip.simulate(preset)
    assert run.summary == doc
    with open(tmp_path / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(run.t)
    table = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    # trajectory.csv prints t with 6 decimals (t is k Ts, exact to 5e-7 s)
    # and every other number with 17 significant digits (a double exactly)
    np.testing.assert_allclose(run.t, table["t"], rtol=0, atol=5e-7)
    for i, name in enumerate(["x", "th1", "th2", "xd", "th1d", "th2d"]):
        np.testing.assert_array_equal(run.state[:, i], table[name])
    np.testing.assert_array_equal(run.u, table["u"])
    names = [k for k in rows[0]]
    assert names[8:11] == ["x_meas", "th1_meas", "th2_meas"], names
    for i, name in enumerate(names[8:11]):
        np.testing.assert_array_equal(run.measured[:, i], table[name])
    for i, name in enumerate(names[11:17]):
        np.testing.assert_array_equal(run.estimate[:, i], table[name])


def test_simulate_options_equal_the_programs():
    doc = run_json("simulate", "--preset", "fig6", "--gain", "30,-200,-700,35,-60,-40",
                   "--x0=0,0.05,-0.05,0,0,0", "--duration", "3", "--ideal")
    run = cpdip.simulate("fig6", gain=[30, -200, -700, 35, -60, -40],
                         x0=[0, 0.05, -0.05, 0, 0, 0], duration=3, ideal=True)
    # the assumptions name the override as each front spells it
    py = dict(run.summary)
    cli = dict(doc)
    names = {"--gain": "gain", "--x0": "x0", "--ideal": "ideal"}
    spelled = []
    for a in cli.pop("assumptions"):
        for option, argument in names.items():
            a = a.replace(option, argument)
        spelled.append(a)
    assert py.pop("assumptions") == spelled
    assert py == cli


def test_batch_equals_the_program():
    doc = run_json("batch", "--preset", "fig6", "--th1", "-0.2:0.2:3", "--th2", "-0.2:0.2:3",
                   "--duration", "3")
    res = cpdip.batch("fig6", th1=np.linspace(-0.2, 0.2, 3), th2=np.linspace(-0.2, 0.2, 3),
                      duration=3)
    assert res.to_dict() == doc
    assert res.count == 9 and len(res.th1_0) == 9


def test_circuit_equals_the_program(tmp_path):
    for mode in ["exact", "paper"]:
        doc = run_json("circuit", "--mode", mode)
        assert cpdip.Model().circuit(mode).to_dict() == doc


def test_the_samples_are_views_not_copies():
    run = cpdip.simulate("fig6", duration=1)
    s = run.state
    assert not s.flags.owndata and not s.flags.writeable
    assert s.base is not None
    # the same memory each time, and alive after the result's name is gone
    assert run.state.__array_interface__["data"][0] == s.__array_interface__["data"][0]
    del run
    assert np.isfinite(s).all() and s.shape[1] == 6


def test_roa_equals_the_program():
    doc = run_json("roa", "--preset", "fig6", "--ray=0,-0.3,0.5,0,0,0", "--tolerance", "1e-2",
                   "--plane", "th1,th2", "--grid", "5,4", "--range", "-0.2:0.2,-0.1:0.1")
    res = cpdip.roa("fig6", ray=[0, -0.3, 0.5, 0, 0, 0], tolerance=1e-2, plane=("th1", "th2"),
                    grid=(5, 4), range=((-0.2, 0.2), (-0.1, 0.1)))
    # the plane's grids come as numpy arrays: the program's lists, with a
    # run's "did not fall" (null) as inf and 'ran' beside
    plane, want = res.pop("plane"), doc.pop("plane")
    assert res == doc
    np.testing.assert_array_equal(plane.pop("caught"), np.array(want.pop("caught"), dtype=bool))
    fell = np.array([[np.inf if v is None else v for v in row] for row in want.pop("fell_at_s")])
    np.testing.assert_array_equal(plane.pop("fell_at_s"), fell)
    assert plane.pop("ran").all()
    np.testing.assert_array_equal(plane.pop("th1"), want.pop("th1"))
    np.testing.assert_array_equal(plane.pop("th2"), want.pop("th2"))
    np.testing.assert_array_equal(plane.pop("boundary"), np.array(want.pop("boundary")).reshape(-1, 2))
    assert plane == want  # the rest: axes, grid, fraction_caught, runs
    assert res["partial"] is False


def test_montecarlo_equals_the_program():
    doc = run_json("montecarlo", "--preset", "fig6", "--samples", "12", "--uncertainty",
                   "cart.mass=0.1,link1.com=0.05", "--seed", "3", "--horizon", "4")
    res = cpdip.montecarlo("fig6", samples=12, uncertainty={"cart.mass": 0.1, "link1.com": 0.05},
                           seed=3, horizon=4)
    assert res == doc


def test_robustness_equals_the_program():
    doc = run_json("robustness", "--preset", "fig7", "--criteria", "cart.mass,actuator.delay,noise.command",
                   "--points", "4", "--horizon", "3")
    res = cpdip.robustness("fig7", criteria=["cart.mass", "actuator.delay", "noise.command"], points=4,
                           horizon=3)
    assert res == doc
    assert [c["name"] for c in res["criteria"]] == ["cart.mass", "actuator.delay", "noise.command"]
    assert cpdip.robustness_criteria()[0] == "cart.mass"
    with pytest.raises(cpdip.InputError, match="criteria"):
        cpdip.robustness("fig7", criteria=["cart.colour"])
    with pytest.raises(cpdip.InputError, match="points"):
        cpdip.robustness("fig7", criteria="cart.mass", points=1)


def test_tune_equals_the_program():
    doc = run_json("tune", "--preset", "fig6", "--budget", "3", "--tolerance", "0.05",
                   "--horizon", "4", "--ray=0,0.1,0,0,0,0")
    res = cpdip.tune("fig6", budget=3, tolerance=0.05, horizon=4, rays=[[0, 0.1, 0, 0, 0, 0]])
    assert res == doc


def test_identify_equals_the_program(tmp_path):
    from conftest import program
    import subprocess
    swing = tmp_path / "swing.csv"
    subprocess.run([program(), "identify", "synth", "--experiment", "elbow-locked", "--out",
                    str(swing)], check=True, capture_output=True, timeout=300)
    doc = run_json("identify", str(swing), "--experiment", "elbow-locked")
    fit = cpdip.identify(swing, experiment="elbow-locked")
    for key in doc:
        if key not in ("record", "experiment"):
            assert fit[key] == doc[key], key
    # and from the array of the same angles, at the file's period
    with open(swing) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    t = np.array([float(r[0]) for r in rows[1:]])
    theta = np.array([float(r[1]) for r in rows[1:]])
    by_array = cpdip.identify(theta, period=float(np.mean(np.diff(t))), experiment="elbow-locked")
    # the same samples; the period from the mean of the steps, not the
    # file's least-squares grid: J within 1e-6 relative
    assert abs(by_array["J"] - doc["J"]) <= 1e-6 * doc["J"]
    synth = cpdip.synth_swing("elbow-locked")
    np.testing.assert_array_equal(synth["theta"], theta)


def test_read_log_equals_log_export(tmp_path):
    from conftest import program
    import subprocess
    log = tmp_path / "run.log"
    subprocess.run([program(), "run", "--preset", "fig6", "--duration", "0.3", "--log", str(log),
                    "--json"], check=True, capture_output=True, timeout=300)
    out = tmp_path / "run.csv"
    subprocess.run([program(), "log", "export", str(log), "--csv", str(out)], check=True,
                   capture_output=True, timeout=300)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    data = cpdip.read_log(log)
    assert len(data["t"]) == len(rows) and data["damaged"] is False
    np.testing.assert_allclose(data["t"], [float(r["t"]) for r in rows], rtol=0, atol=5e-7)
    for name in ["x", "th1", "u", "x_meas", "th2d_est", "u_controller", "cycle"]:
        np.testing.assert_array_equal(data[name], [float(r[name]) for r in rows], err_msg=name)
    assert data["supervisor"] == [r["supervisor"] for r in rows]
    assert data["header"]["scenario"] if isinstance(data["header"], dict) else True


def test_the_drive_study_equals_the_program():
    assert cpdip.study_drive() == run_json("study", "drive")


def test_reproduce_equals_the_program():
    doc, text = cpdip.reproduce()
    assert doc == run_json("reproduce")
    assert "== Stage 1: the rig ==" in text and "Stage 7" in text


def test_report_writes_the_programs_page(tmp_path):
    a = cpdip.report(tmp_path / "py", basin_grid=5)
    b = run_json("report", "--out", str(tmp_path / "cli"), "--basin-grid", "5")
    assert sorted(a["csv"]) == sorted(b["csv"]) and a["decimation"] == b["decimation"]
    # the same page but the build's name in it
    page_py = (tmp_path / "py" / "report.html").read_text()
    page_cli = (tmp_path / "cli" / "report.html").read_text()
    assert abs(len(page_py) - len(page_cli)) < 200
    for name in b["csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with pytest.raises(cpdip.InputError, match="basin_grid 1"):
        cpdip.report(tmp_path / "bad", basin_grid=1)
