"""Tests of the Python module: the CLI's JSON, MODEL.md's check values, numpy shapes, errors."""

import json
import os
import pathlib
import subprocess
import time

import numpy as np
import pytest

import pkm

ROOT = pathlib.Path(__file__).resolve().parents[3]
SHARED = ROOT.parent / "shared"


def cli_binary():
    path = os.environ.get("PKM_BIN") or str(ROOT / "target" / "release" / "pkm")
    if not pathlib.Path(path).exists():
        pytest.fail(f"the pkm binary is needed to compare with the CLI: {path} (build it or set PKM_BIN)")
    return path


def cli_json(*args, code=0):
    out = subprocess.run([cli_binary(), *args], capture_output=True, text=True)
    assert out.returncode == code, out.stderr
    return json.loads(out.stdout)


# Wall-clock times differ from run to run; everything else must be equal.
TIMES = {"seconds", "search_seconds"}


def without_times(v):
    if isinstance(v, dict):
        return {k: without_times(x) for k, x in v.items() if k not in TIMES}
    if isinstance(v, list):
        return [without_times(x) for x in v]
    return v


@pytest.fixture(scope="module")
def robot():
    return pkm.Robot.preset()


def test_model_check_values(robot):
    out = pkm.evaluate(robot, pkm.Geometry.preset("cf1"), np.array([[0.0, 0.70, 0.0, 0.0]]), load=(0, 0, 0))
    assert out["det"][0] == pytest.approx(0.0273146, abs=1e-6)
    assert out["ots_min_deg"][0] == pytest.approx(3.53, abs=0.01)
    np.testing.assert_allclose(out["forces_N"][0], [21.82, 33.91, -49.35, 139.18], atol=0.01)
    # Limb 4 joins the platform origin to its base anchor (ds, 0, 0): q4 = |(−0.15, 0.70)|.
    assert out["q"][0, 3] == pytest.approx(np.hypot(0.15, 0.70), abs=1e-12)


def test_shapes_dtypes_and_nan_where_singular(robot):
    traj = pkm.Trajectory.builtin("tr1")
    times, poses = traj.sample(0.01)
    assert times.shape == (1001,) and poses.shape == (1001, 4)
    assert times.dtype == np.float64 and poses.dtype == np.float64
    out = pkm.evaluate(robot, pkm.Geometry.preset("cf0"), poses, velocities=np.zeros_like(poses))
    assert set(out) == {"q", "det", "ots_min_deg", "joint_angles_deg", "forces_N", "inertial_forces_N"}
    for key, shape in [("q", (1001, 4)), ("det", (1001,)), ("ots_min_deg", (1001,)),
                       ("joint_angles_deg", (1001, 4)), ("forces_N", (1001, 4))]:
        assert out[key].shape == shape and out[key].dtype == np.float64, key
    # CF0 crosses det Φx = 0 at xm = 0 (t = 2.4 s): the sign changes there.
    k = int(np.argmin(np.abs(poses[:, 0])))
    assert np.sign(out["det"][k - 5]) != np.sign(out["det"][k + 5])
    exact = pkm.evaluate(robot, pkm.Geometry.preset("cf0"), [[0, 0.72, 0, 0]])  # a list is fine
    assert abs(exact["det"][0]) < 1e-12
    assert np.isnan(exact["forces_N"]).all()


def test_check_equals_the_cli_json(robot):
    r = pkm.check(robot, pkm.Geometry.preset("cf0"), "tr1")
    assert r.feasible is False
    assert without_times(r.to_dict()) == without_times(cli_json("--geometry", "cf0", "check", "tr1", "--json", code=1))
    r = pkm.check(robot, pkm.Geometry.preset("cf1"), "tr2", profile="lab", stroke_margin_mm=5, tolerance=(1, 0.5), builds=16)
    cli = cli_json("--geometry", "cf1", "check", "tr2", "--profile", "lab", "--stroke-margin-mm", "5",
                   "--tolerance", "1,0.5", "--builds", "16", "--json", code=0 if r.feasible else 1)
    assert without_times(r.to_dict()) == without_times(cli)


def test_the_verdicts_and_the_caps_are_the_cores_in_python_and_the_cli(robot):
    # One gate: Python's flag, the JSON's "usable" and the CLI's exit code agree.
    for geometry, code in [("cf0", 1), ("cf1", 0)]:
        r = pkm.check(robot, pkm.Geometry.preset(geometry), "tr1")
        cli = cli_json("--geometry", geometry, "check", "tr1", "--json", code=code)
        assert r.feasible is (code == 0) and r["usable"] is (code == 0) and cli["usable"] is (code == 0)
    assert r.to_dict().get("reason") is None
    bad = pkm.check(robot, pkm.Geometry.preset("cf0"), "tr1")
    assert bad["reason"]["kind"] == "nominal" and abs(bad["reason"]["t"] - 2.40) < 0.01
    # A nominally feasible layout whose builds fail is not usable, here as at the shell.
    r = pkm.check(robot, pkm.Geometry.preset("cf1"), "tr2", profile="lab", tolerance=(8, 4), builds=16)
    cli = cli_json("check", "tr2", "--profile", "lab", "--tolerance", "8,4", "--builds", "16", "--json", code=1)
    assert r["feasible"] and not r.feasible and r["reason"]["kind"] == "build"
    assert without_times(r.to_dict()) == without_times(cli)
    c = pkm.certify(robot, pkm.Geometry.preset("cf0"), "tr1")
    assert not c.feasible and c["usable"] is False and c["reason"]["kind"] == "certificate"
    # The same caps refuse the same values, named as each front end names them.
    with pytest.raises(ValueError, match=r"builds: at most 100000, got 1000000000"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", tolerance=(1, 0.5), builds=10**9)
    with pytest.raises(ValueError, match=r"builds: the builds lie within a tolerance box"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", builds=10)
    with pytest.raises(ValueError, match=r"dt: must be a time step"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", dt=0)
    with pytest.raises(ValueError, match=r"boxes: must be between 1"):
        pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", boxes=0)
    with pytest.raises(ValueError, match=r"starts: must be between 1 and 100000, got 200000"):
        pkm.optimize(robot, "tr1", starts=200000)
    with pytest.raises(ValueError, match=r"builds: at most 100000, got 3000000"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", tolerance=(1, 0.5), builds=3000000)
    # The velocity cap and the seeds × starts cap, as `pkm pose --velocity 1e200,0,0,0` and
    # `pkm optimize tr1 --seeds 200 --starts 1000` refuse them.
    with pytest.raises(ValueError, match=r"velocities row 0: component 1 is not a plausible rate .*, got 1e200"):
        pkm.evaluate(robot, pkm.Geometry.preset("cf1"), np.array([[0.0, 0.7, 0.0, 0.0]]),
                     velocities=np.array([[1e200, 0.0, 0.0, 0.0]]))
    cli_fails = subprocess.run([cli_binary(), "pose", "--pose", "0,0.7,0,0", "--velocity", "1e200,0,0,0"],
                               capture_output=True, text=True)
    assert cli_fails.returncode == 2 and "--velocity: component 1 is not a plausible rate" in cli_fails.stderr
    with pytest.raises(ValueError, match=r"seeds"):
        pkm.optimize(robot, "tr1", seeds=200, starts=1000)
    cli_fails = subprocess.run([cli_binary(), "optimize", "tr1", "--seeds", "200", "--starts", "1000"],
                               capture_output=True, text=True)
    assert cli_fails.returncode == 2 and "--seeds" in cli_fails.stderr
    # A robust search that fails says why, here as at the shell.
    o = pkm.optimize(robot, "tr5", starts=8, profile="lab", tolerance=(8, 4))
    cli = cli_json("optimize", "tr5", "--starts", "8", "--profile", "lab", "--tolerance", "8,4", "--json", code=1)
    assert o["feasible"] and not o.feasible and o["reason"]["kind"] == "build"
    assert without_times(o.to_dict()) == without_times(cli)
    # The capacity is held when asked for, as --capacity does.
    r = pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", capacity=True)
    cli = cli_json("check", "tr1", "--capacity", "--json", code=0 if r.feasible else 1)
    assert r["limits"]["capacity_N"] is not None and without_times(r.to_dict()) == without_times(cli)


def test_optimize_equals_the_cli_json_and_reports_progress(robot):
    seen = []
    r = pkm.optimize(robot, "tr5", vars=7, starts=24, progress=seen.append)
    assert r.feasible and r["dense_feasible"]
    assert seen == list(range(1, 25))
    cli = cli_json("optimize", "tr5", "--vars", "7", "--starts", "24", "--json")
    assert without_times(r.to_dict()) == without_times(cli)
    g = pkm.Geometry.from_values(r["geometry"])
    c = pkm.certify(robot, g, "tr5")
    assert c.feasible and c["certified"]
    cli = cli_json("--geometry-values", ",".join(repr(v) for v in r["geometry"]), "certify", "tr5", "--json")
    assert without_times(c.to_dict()) == without_times(cli)


def test_optimize_takes_every_option_of_the_command(robot):
    # The search's own settings, as `pkm optimize` takes them; progress counts every start the
    # search solves (160 + 16 angle corners) and ends at that total.
    seen = []
    r = pkm.optimize(robot, "tr1", angle_corners=1, hops=1, polish=1, screen_evals=20, dense_rounds=1,
                     progress=seen.append)
    assert r["starts"] == 176
    assert seen == list(range(1, 177))
    cli = cli_json("optimize", "tr1", "--angle-corners", "1", "--hops", "1", "--polish", "1",
                   "--screen-evals", "20", "--dense-rounds", "1", "--json")
    assert without_times(r.to_dict()) == without_times(cli)
    b = pkm.optimize(robot, "tr1", starts=4, bounds=[(0.3, 0.5), (0.15, 0.3), (-0.15, 0.15), (0.1, 3.0),
                                                     (0.1, 3.0), (0.1, 3.0), (0.1, 3.0)])
    cli = cli_json("optimize", "tr1", "--starts", "4", "--bounds",
                   "0.3:0.5,0.15:0.3,-0.15:0.15,0.1:3,0.1:3,0.1:3,0.1:3", "--json")
    assert without_times(b.to_dict()) == without_times(cli)


def test_study_equals_the_cli_results_json(robot):
    r = pkm.study(robot, starts=16, catalogue="none")
    assert r.feasible
    cli = cli_json("study", "--starts", "16", "--catalogue", "none", "--json")
    assert without_times(r.to_dict()) == without_times(cli)
    assert all(e["7v"]["certificate"]["certified"] for e in r["exercises"].values())


def test_holes_plan_and_fk_all_equal_the_cli(robot):
    h = pkm.holes(robot, "tr1", no_continuous=True)
    assert h.feasible
    assert without_times(h.to_dict()) == without_times(cli_json("holes", "tr1", "--no-continuous", "--json"))
    p = pkm.plan(robot, ["tr1", "tr2", "tr6"])
    assert p.feasible is False and p["unserved"] == ["tr6"]
    assert without_times(p.to_dict()) == without_times(cli_json("plan", "tr1,tr2,tr6", "--json", code=1))
    s = pkm.holes(robot, ["tr1", "tr6"], suggest=True)
    assert s.feasible and s["served_already"] == ["tr1"] and len(s["new_holes"]) == 1
    assert without_times(s.to_dict()) == without_times(cli_json("holes", "tr1,tr6", "--suggest", "--json"))
    with pytest.raises(ValueError, match="given twice"):
        pkm.holes(robot, ["tr6", "tr6"], suggest=True)
    with pytest.raises(ValueError, match="one exercise"):
        pkm.holes(robot, ["tr1", "tr6"])
    with pytest.raises(ValueError, match="only with suggest"):
        pkm.holes(robot, "tr1", grid="grid.toml")
    # The dense grid every question takes: a sample count, as `--samples`.
    coarse = pkm.holes(robot, "tr1", no_continuous=True, samples=101)
    assert coarse["samples"] == 101
    assert without_times(coarse.to_dict()) == without_times(
        cli_json("holes", "tr1", "--no-continuous", "--samples", "101", "--json"))
    with pytest.raises(ValueError, match=r"^dt: the sampling step must be between"):
        pkm.holes(robot, "tr1", dt=2.0)
    with pytest.raises(ValueError, match=r"^tolerance: is not used by a plan"):
        pkm.plan(robot, ["tr1", "tr2"], tolerance=(1, 0.5))
    q = pkm.evaluate(robot, pkm.Geometry.preset("cf1"), np.array([[0.0, 0.7, 0.0, 0.0]]))["q"][0]
    modes = pkm.fk_all(robot, pkm.Geometry.preset("cf1"), list(q))
    assert modes["complete"] and len(modes["solutions"]) >= 2


def test_trajectories_from_text_and_lab_files(robot):
    t = pkm.Trajectory.from_toml('name = "mine"\n[start]\nx_m = 0.0\nz_m = 0.7\n[[segment]]\nkind = "hold"\nduration_s = 1.5\n')
    assert t.name == "mine" and t.duration == pytest.approx(1.5)
    assert pkm.check(robot, pkm.Geometry.preset("cf1"), t).feasible
    lab = SHARED / "data" / "upv-lab" / "ref_cart_TRR15_CF1_VNS1.txt"
    if not lab.exists():
        if os.environ.get("CI"):
            pytest.fail(f"lab file {lab} is missing in CI")
        pytest.skip(f"lab file {lab} is absent")
    rec = pkm.Trajectory.from_file(lab)
    times, poses = rec.sample(0.01)
    assert poses.shape[1] == 4 and times[-1] == pytest.approx(rec.duration)
    r = pkm.check(robot, pkm.Geometry.preset("cf1"), rec)
    cli = cli_json("--geometry", "cf1", "check", "--cart", str(lab), "--json", code=0 if r.feasible else 1)
    assert without_times(r.to_dict()) == without_times(cli)


def test_the_5p_runs_the_labs_exercise_with_its_force_as_the_cli(robot):
    folder = SHARED / "data" / "upv-lab" / "bio" / "mus12"
    if not folder.exists():
        if os.environ.get("CI"):
            pytest.fail(f"lab folder {folder} is missing in CI")
        pytest.skip(f"lab folder {folder} is absent")
    five = pkm.Robot.preset("upv-5p")
    cf1 = pkm.Geometry.preset("cf1", five)
    assert cf1.values()[:4] == pytest.approx([0.5, 0.45, 0.45, 0.15])
    ex = pkm.Trajectory.from_lab_dir(folder, five, cf1)
    assert ex.has_force and not pkm.Trajectory.builtin("tr1").has_force
    r = pkm.check(five, cf1, ex, profile="lab")
    cli = cli_json("--robot", "upv-5p", "--geometry", "cf1", "check", "--lab-dir", str(folder),
                   "--profile", "lab", "--json")
    assert r.feasible
    assert without_times(r.to_dict()) == without_times(cli)
    assert all(h > 0 for h in r["margins"]["force_headroom_N"])
    # The same poses with the force file given apart are the same exercise.
    again = pkm.Trajectory.from_file(folder / "TrayCart.txt").with_force_file(folder / "TrayFuerza.txt")
    assert pkm.check(five, cf1, again, profile="lab")["max_abs_force_N"] == r["max_abs_force_N"]
    h = pkm.holes(five, str(folder), profile="lab", no_continuous=True)
    assert h["searched"] == 49
    with pytest.raises(ValueError, match="cf1, cf2"):
        pkm.Geometry.preset("cf0", five)
    with pytest.raises(ValueError, match="leaves no room below limb 1's 45"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", angle_margin_deg=74)
    with pytest.raises(ValueError, match="a geometry goes with its robot"):
        pkm.Trajectory.from_lab_dir(folder, geometry=cf1)
    assert pkm.Trajectory.from_lab_dir(folder, five).has_force


def test_bad_input_raises_value_error_with_the_library_message(robot):
    with pytest.raises(ValueError, match="unknown geometry preset 'cf42'"):
        pkm.Geometry.preset("cf42")
    with pytest.raises(ValueError, match="tr99"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr99")
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        pkm.evaluate(robot, pkm.Geometry.preset("cf1"), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="poses row 1: .*above the base plane"):
        pkm.evaluate(robot, pkm.Geometry.preset("cf1"), np.array([[0, 0.7, 0, 0], [0, -0.1, 0, 0]], dtype=float))
    with pytest.raises(ValueError, match="profile"):
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", profile="factory")
    with pytest.raises(ValueError, match="tolerance"):
        pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", tolerance=(60, 0))
    with pytest.raises(ValueError, match="expected 7 numbers"):
        pkm.Geometry.from_seven([0.4, 0.3])
    with pytest.raises(ValueError, match="robot.toml:1:9"):
        pkm.Robot.from_toml("name = [")


def test_a_failing_progress_callback_stops_the_call_with_its_error(robot):
    def stop(n):
        if n == 3:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        pkm.optimize(robot, "tr1", starts=40, progress=stop)
    # The library is usable again afterwards.
    assert pkm.optimize(robot, "tr1", starts=4).feasible


def test_vectorised_evaluation_beats_a_python_loop(robot):
    g = pkm.Geometry.preset("cf1")
    rng = np.random.default_rng(1)
    poses = np.array([0.02, 0.71, 0.1, -0.05]) + rng.normal(0, 0.01, (10_000, 4))
    one = min(_timed(lambda: pkm.evaluate(robot, g, poses)) for _ in range(10))
    loop = _timed(lambda: [pkm.evaluate(robot, g, p.reshape(1, 4)) for p in poses])
    # The 50 times of the target is measured by examples/bench_evaluate.py (45-80 times on 2
    # cores, BENCHMARKS.md); this floor only catches a per-pose overhead creeping in.
    assert loop / one >= 20, f"one call {one:.4f} s, loop {loop:.4f} s"


def test_evaluation_reads_any_array_layout_and_the_velocities(robot):
    g = pkm.Geometry.preset("cf1")
    rng = np.random.default_rng(2)
    poses = np.array([0.02, 0.71, 0.1, -0.05]) + rng.normal(0, 0.01, (700, 4))
    vel = rng.normal(0, 0.02, (700, 4))
    ref = pkm.evaluate(robot, g, poses, vel)
    # Fortran order and a strided view are copied to rows; the values are the same bits.
    for p, v in [(np.asfortranarray(poses), np.asfortranarray(vel)),
                 (np.repeat(poses, 2, axis=0)[::2], np.repeat(vel, 2, axis=0)[::2])]:
        assert not p.flags["C_CONTIGUOUS"]
        out = pkm.evaluate(robot, g, p, v)
        for key in ref:
            np.testing.assert_array_equal(out[key], ref[key])
    # Row i of a batch is the single-pose call on row i.
    for i in [0, 255, 256, 699]:
        one = pkm.evaluate(robot, g, poses[i:i + 1], vel[i:i + 1])
        for key in ref:
            np.testing.assert_array_equal(one[key][0], ref[key][i])
    # Shapes and types are named.
    for bad_poses, what in [(poses[0], "shape \\[4\\]"), ([["a", 1, 2, 3]], "array of numbers"),
                            (np.zeros((2, 2, 4)), "shape \\[2, 2, 4\\]")]:
        with pytest.raises(ValueError, match=what):
            pkm.evaluate(robot, g, bad_poses)
    # Velocities are checked like the poses.
    bad = vel.copy()
    bad[3, 1] = np.nan
    # (the core's rate rule, as for `pkm pose --velocity`: components count from 1)
    with pytest.raises(ValueError, match="velocities row 3: component 2 is not a plausible rate"):
        pkm.evaluate(robot, g, poses, bad)
    # Friction follows q̇: the velocities change the forces, not the geometry.
    still = pkm.evaluate(robot, g, poses)
    np.testing.assert_array_equal(still["q"], ref["q"])
    assert np.abs(still["forces_N"] - ref["forces_N"]).max() > 1.0


def _timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def test_ctrl_c_stops_a_long_call(robot):
    import signal
    import threading

    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        pkm.study(robot)  # about 10 s when left to run
    assert time.perf_counter() - start < 4.0
    assert pkm.optimize(robot, "tr1", starts=4).feasible


def test_ctrl_c_stops_a_check_of_many_builds(robot):
    import signal
    import threading

    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # 100,000 builds of Tr1: minutes when left to run.
        pkm.check(robot, pkm.Geometry.preset("cf1"), "tr1", tolerance=(1, 0.5), builds=100000)
    assert time.perf_counter() - start < 3.0


def test_the_readmes_python_example_runs():
    text = (ROOT / "crates" / "pkm-py" / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Python: `import pkm`"):]
    code = section[section.index("```python") + len("```python"):]
    code = code[: code.index("```")]
    code = code.replace("progress=print", "progress=lambda n: None")
    namespace = {}
    exec(compile(code, "crates/pkm-py/README.md", "exec"), namespace)
    assert namespace["r"].kind == "check" and namespace["best"].feasible


def test_a_wrench_box_holds_the_capacity_for_every_wrench_as_at_the_shell(robot):
    cf1 = pkm.Geometry.preset("cf1")
    box = (134.0, 50.0, 134.0, 5.0, 5.0, 5.0)
    r = pkm.check(robot, cf1, "tr1", capacity=True, wrench_box=box)
    cli = cli_json("check", "tr1", "--capacity", "--wrench-box", "134,50,134,5,5,5", "--json", code=1)
    assert not r.feasible and without_times(r.to_dict()) == without_times(cli)
    worst = r["margins"]["worst_case"]["forces_N"]
    assert all(w >= n for w, n in zip(worst, r["margins"]["limb_max_abs_force_N"]))
    c = pkm.certify(robot, cf1, "tr1", capacity=True, wrench_box=tuple(0.05 * v for v in box))
    assert c.feasible and c["certified"]
    with pytest.raises(ValueError, match=r"wrench_frame: is the frame of a wrench box"):
        pkm.check(robot, cf1, "tr1", wrench_frame="fixed")
    with pytest.raises(ValueError, match=r"wrench_frame: .*neither platform nor fixed"):
        pkm.check(robot, cf1, "tr1", wrench_box=box, wrench_frame="world")


def test_the_objective_is_chosen_as_at_the_shell(robot):
    r = pkm.optimize(robot, "tr1", starts=8, capacity=True, objective="worst-case")
    cli = cli_json("optimize", "tr1", "--starts", "8", "--capacity", "--objective", "worst-case", "--json")
    assert r.feasible and r["objective"] == "worst-case"
    assert without_times(r.to_dict()) == without_times(cli)
    with pytest.raises(ValueError, match=r"objective: 'max' is not one of sum-squares, worst-case, headroom"):
        pkm.optimize(robot, "tr1", objective="max")


def test_evaluate_takes_accelerations_and_the_force_model_as_at_the_shell(robot):
    cf1 = pkm.Geometry.preset("cf1")
    poses = np.array([[0.01, 0.71, 0.05, -0.03], [0.0, 0.70, 0.0, 0.0]])
    rates = np.array([[0.05, 0.02, 0.1, 0.1], [0.0, 0.0, 0.0, 0.0]])
    accels = np.array([[0.8, 0.5, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    quasi = pkm.evaluate(robot, cf1, poses, velocities=rates, accelerations=accels, load=(0, 0, 0))
    full = pkm.evaluate(robot, cf1, poses, velocities=rates, accelerations=accels, load=(0, 0, 0),
                        dynamics="full")
    cli = cli_json("--geometry", "cf1", "pose", "--pose", "0.01,0.71,0.05,-0.03", "--velocity",
                   "0.05,0.02,0.1,0.1", "--acceleration", "0.8,0.5,1,1", "--dynamics", "full", "--json")
    assert np.allclose(full["forces_N"][0], cli["forces_N"], rtol=0, atol=1e-9)
    assert np.allclose(full["inertial_forces_N"][0], cli["inertial_forces_N"], rtol=0, atol=1e-9)
    # Full = quasi-static + the inertial share; at rest (row 2) inertia asks nothing.
    assert np.allclose(full["forces_N"], quasi["forces_N"] + quasi["inertial_forces_N"], rtol=0, atol=1e-9)
    assert np.all(full["inertial_forces_N"][1] == 0.0)
    assert np.abs(full["inertial_forces_N"][0]).max() > 5.0
    with pytest.raises(ValueError, match=r"accelerations: expected shape \(2, 4\)"):
        pkm.evaluate(robot, cf1, poses, accelerations=np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"accelerations row 0"):
        pkm.evaluate(robot, cf1, poses, accelerations=np.full((2, 4), 1e9))
    with pytest.raises(ValueError, match=r"dynamics: 'fast' is not a force model"):
        pkm.evaluate(robot, cf1, poses, dynamics="fast")


def test_check_and_certify_take_the_force_model_as_at_the_shell(robot):
    cf1 = pkm.Geometry.preset("cf1")
    r = pkm.check(robot, cf1, "tr8", capacity=True, dynamics="full")
    cli = cli_json("--geometry", "cf1", "check", "tr8", "--capacity", "--dynamics", "full", "--json", code=1)
    assert without_times(r.to_dict()) == without_times(cli)
    assert r["inertia"]["dynamics"] == "full" and r["statics"]["dynamics"] == "full"
    c = pkm.certify(robot, cf1, "tr8", capacity=True, dynamics="full")
    assert c["statics"]["dynamics"] == "full"


def test_a_wrench_polytope_file_as_at_the_shell(robot, tmp_path):
    f = tmp_path / "drawer.toml"
    f.write_text('frame = "platform"\nvertices = [[0, 0, 0, 0, 0, 5], [134, 0, 0, 0, 0, -5]]\n')
    cf1 = pkm.Geometry.preset("cf1")
    r = pkm.check(robot, cf1, "tr1", capacity=True, wrench_polytope=str(f))
    cli = cli_json("--geometry", "cf1", "check", "tr1", "--capacity", "--wrench-polytope", str(f), "--json",
                   code=0 if r.feasible else 1)
    assert without_times(r.to_dict()) == without_times(cli)
    assert len(r["limits"]["wrench_box"]["vertices"]) == 2
    with pytest.raises(ValueError, match=r"wrench_polytope: .*box or a polytope"):
        pkm.check(robot, cf1, "tr1", wrench_polytope=str(f), wrench_box=(1, 1, 1, 1, 1, 1))


def test_holes_and_plan_take_the_wrench_set_and_the_force_model_as_at_the_shell(robot):
    box = (20.0, 0.0, 20.0, 1.0, 1.0, 1.0)
    h = pkm.holes(robot, "tr1", no_continuous=True, capacity=True, wrench_box=box, dynamics="full")
    cli = cli_json("holes", "tr1", "--no-continuous", "--capacity", "--wrench-box", "20,0,20,1,1,1",
                   "--dynamics", "full", "--json", code=0 if h.feasible else 1)
    assert without_times(h.to_dict()) == without_times(cli)
    quasi = pkm.holes(robot, "tr1", no_continuous=True, capacity=True, wrench_box=box)
    assert h.feasible and h["best"]["objective_N2"] != quasi["best"]["objective_N2"]
    p = pkm.plan(robot, ["tr1", "tr8"], capacity=True, dynamics="full", payload=True)
    cli = cli_json("plan", "tr1,tr8", "--capacity", "--dynamics", "full", "--payload", "--json",
                   code=0 if p.feasible else 1)
    assert without_times(p.to_dict()) == without_times(cli)


def test_plan_reports_progress_per_exercise(robot):
    seen = []
    p = pkm.plan(robot, ["tr1", "tr2"], progress=seen.append)
    assert p.feasible and len(seen) >= 2 and seen == sorted(seen)
    with pytest.raises(ZeroDivisionError):
        pkm.plan(robot, ["tr1", "tr2"], progress=lambda n: 1 / 0)


def test_certify_reports_progress_per_piece_of_the_exercise(robot):
    seen = []
    c = pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", progress=seen.append)
    cli = cli_json("--geometry", "cf1", "certify", "tr1", "--json", code=0)
    assert c.feasible and c.to_dict()["certified"] == cli["certified"]
    # Tr1 lasts 10 s, proven in pieces of at most 0.5 s: one step each (pieces are proven on
    # both cores, so two steps may arrive out of order).
    assert len(seen) >= 20 and sorted(seen) == list(range(1, len(seen) + 1))
    with pytest.raises(ZeroDivisionError):
        pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", progress=lambda n: 1 / 0)


def test_check_reports_progress_per_block_of_samples_and_per_build(robot):
    seen = []
    cf1 = pkm.Geometry.preset("cf1")
    c = pkm.check(robot, cf1, "tr1", tolerance=(1, 0.5), builds=40, progress=seen.append)
    builds = c.to_dict()["tolerance"]["builds_checked"]
    # Tr1's 1001 samples are less than one block of 1024: one step for them (the progress ends
    # at its total), then one per build.
    assert builds > 40 and seen == list(range(1, builds + 2))
    with pytest.raises(TypeError):
        pkm.check(robot, cf1, "tr1", progress=5)


def test_evaluate_takes_at_most_ten_million_poses_a_call(robot):
    cf1 = pkm.Geometry.preset("cf1")
    # A broadcast view: no memory behind its 10,000,001 rows, and none is allocated before
    # the refusal.
    rows = np.broadcast_to(np.array([0.0, 0.7, 0.0, 0.0]), (10_000_001, 4))
    with pytest.raises(ValueError, match="at most 10000000 rows per call"):
        pkm.evaluate(robot, cf1, rows)
    r = pkm.evaluate(robot, cf1, rows[:3])
    assert r["q"].shape == (3, 4)


def test_certify_says_what_a_large_box_budget_allows_before_it_runs(robot):
    import warnings

    # 5,000,000 boxes of one layout: about 3 min at most, said as a warning (the CLI's
    # stderr line); the default budget's 67 s is not.
    with pytest.warns(UserWarning, match=r"5000000 boxes allows up to about 3 min on 2 cores"):
        c = pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", boxes=5_000_000)
    assert c.feasible
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1")


def test_a_progress_that_is_not_callable_is_refused_before_any_work(robot):
    for call in (lambda: pkm.certify(robot, pkm.Geometry.preset("cf1"), "tr1", progress=5),
                 lambda: pkm.optimize(robot, "tr1", starts=4, progress=5),
                 lambda: pkm.plan(robot, ["tr1"], progress="yes"),
                 lambda: pkm.holes(robot, "tr1", progress=5)):
        t0 = time.perf_counter()
        with pytest.raises(TypeError, match=r"progress: expected a callable .*got (int|str)"):
            call()
        assert time.perf_counter() - t0 < 0.5


def test_exercise_generates_the_prescription_as_at_the_shell(robot, tmp_path):
    patient = tmp_path / "patient.toml"
    patient.write_text(subprocess.run([cli_binary(), "exercise", "patient"], capture_output=True, text=True, check=True).stdout)
    ex = pkm.exercise("knee-extension", str(patient), from_deg=90, to_deg=80, speed_deg_s=10, hold_s=2, reps=3)
    cli = cli_json("exercise", "knee-extension", "--from", "90", "--to", "80", "--speed", "10", "--hold", "2", "--reps", "3", "--patient", str(patient), "--json")
    assert ex["pose"].shape == (cli["derived"]["samples"], 4)
    assert np.array_equal(ex["pose"], np.array(cli["samples"]["pose"]))
    assert np.array_equal(ex["knee_deg"], np.array(cli["samples"]["knee_deg"]))
    assert ex["derived"] == cli["derived"]
    assert ex["force"] is None
    assert abs(ex["derived"]["peak_speed"] - 10.0) < 1e-6
    # The exercise is a trajectory every call takes, and its text a file pkm reads.
    r = pkm.check(robot, pkm.Geometry.preset("cf1"), ex["trajectory"])
    assert r["samples"] == len(ex["t"])
    assert "kind = \"knee-extension\"" in ex["prescription"]
    # A dict is a patient too; a drawer carries its force.
    leg = {"hip_m": [0.19, 1.622], "thigh_m": 0.45, "tibia_m": 0.396, "ankle_m": [0.0, 0.0, 0.118], "side": "left"}
    d = pkm.exercise("drawer", leg, knee_deg=25, shift_mm=6, force_n=134)
    assert d["force"].shape == (len(d["t"]), 4)
    assert abs(np.hypot(d["force"][250, 0], d["force"][250, 1]) - 134.0) < 1e-9
    i = pkm.inspect(ex["trajectory"], str(patient))
    assert i["reachable"] and abs(i["knee_deg"]["min"] - 80.0) < 1e-9
    assert i["knee_deg_series"].shape == (len(ex["t"]),)
    with pytest.raises(ValueError, match="2T2R"):
        pkm.exercise("varus", str(patient))
    with pytest.raises(ValueError, match="shift_mm does not apply"):
        pkm.exercise("knee-extension", str(patient), from_deg=90, to_deg=80, speed_deg_s=10, shift_mm=3)
    with pytest.raises(TypeError):
        pkm.exercise("knee-extension", 5, from_deg=90, to_deg=80, speed_deg_s=10)


def test_session_equals_the_cli_and_refuses_a_bad_window(robot):
    folder = SHARED / "data" / "upv-lab" / "sessions" / "exp_16_03_2021-13_22_25"
    if not folder.is_dir():
        if os.environ.get("CI"):
            raise AssertionError(f"{folder} is missing in CI")
        pytest.skip("the lab's sessions are absent")
    cf1 = pkm.Geometry.preset("cf1")
    s = pkm.session(robot, cf1, str(folder))
    assert s.kind == "session" and s.feasible
    assert s.to_dict() == cli_json("session", str(folder), "--geometry", "cf1", "--json")
    assert s["fk"]["max_residual_m"] <= 1e-4
    assert s["evader"]["max_change_m"][2] > 0.005
    w = pkm.session(robot, cf1, str(folder), from_s=10.0, to_s=20.0, traces=True)
    assert w["window_s"] == [10.0, 20.0] and len(w["traces"]["fk_t"]) > 900
    with pytest.raises(ValueError, match="to_s"):
        pkm.session(robot, cf1, str(folder), from_s=20.0, to_s=10.0)
    with pytest.raises(ValueError, match="newton_per_volt"):
        pkm.session(robot, cf1, str(folder), newton_per_volt=[1, 1, 1, -1])


def test_calibrate_equals_the_cli_and_its_robot_loads(robot):
    base = SHARED / "data" / "upv-lab" / "sessions"
    a, b = base / "exp_16_03_2021-13_22_25", base / "exp_24_03_2021-14_23_09"
    if not a.is_dir():
        if os.environ.get("CI"):
            raise AssertionError(f"{a} is missing in CI")
        pytest.skip("the lab's sessions are absent")
    cf1 = pkm.Geometry.preset("cf1")
    c = pkm.calibrate(robot, cf1, [str(a), str(b)])
    assert c.kind == "calibrate" and c.feasible == c["accepted"]
    assert c.to_dict() == cli_json("calibrate", str(a), str(b), "--geometry", "cf1", "--json")
    calibrated = pkm.Robot.from_dict(c["calibrated_robot"])
    assert calibrated.name == "upv-3ups-rpu-calibrated"
    naive = pkm.calibrate(robot, cf1, [str(a)], validate=[str(b)], registration=False, correlated_rows=1)
    assert not naive.feasible and "worse than the nominal" in naive["reason"]
    with pytest.raises(ValueError, match="one session cannot judge its own fit"):
        pkm.calibrate(robot, cf1, [str(a)])


QUESTIONS = {"pose", "fk", "check", "track", "patient", "exercise", "reach", "export", "certify",
             "optimize", "holes", "plan", "study", "session", "calibrate", "report"}


def test_the_stubs_state_the_compiled_functions_keywords_and_defaults():
    import ast
    import inspect

    stubs = ast.parse((ROOT / "crates/pkm-py/python/pkm/_pkm.pyi").read_text())
    compared = 0
    for node in stubs.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        compiled = inspect.signature(getattr(pkm._pkm, node.name))
        args = node.args
        positional = args.posonlyargs + args.args
        stated = {a.arg: None for a in positional + args.kwonlyargs}
        with_default = {}
        for a, d in zip(positional[len(positional) - len(args.defaults):], args.defaults):
            stated[a.arg] = with_default[a.arg] = ast.literal_eval(d)
        for a, d in zip(args.kwonlyargs, args.kw_defaults):
            if d is not None:
                stated[a.arg] = with_default[a.arg] = ast.literal_eval(d)
        names = [n for n, p in compiled.parameters.items() if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
        assert set(names) == set(stated), (node.name, set(names) ^ set(stated))
        for n in names:
            default = compiled.parameters[n].default
            if default is not inspect.Parameter.empty and default is not Ellipsis:
                assert stated[n] == default, (node.name, n, stated[n], default)
        compared += 1
        # A question's keyword that is a field of its request has the request's default (stated
        # once, in the core; the schema shows it), whatever the compiled signature can show.
        if node.name in QUESTIONS:
            props = pkm.schema(node.name)["request"]["properties"]
            for n, default in with_default.items():
                if n in props and "default" in props[n] and not isinstance(props[n]["default"], (dict, list)):
                    assert default == props[n]["default"], (node.name, n, default, props[n]["default"])
    assert compared >= 15


def test_every_request_field_of_every_question_is_a_keyword():
    doc = pkm.schema()
    assert set(doc) == QUESTIONS
    # The one required field (an exercise's or a reach's prescription), as the CLI gives it.
    leg = {"hip_m": [0.45, 1.214], "thigh_m": 0.45, "tibia_m": 0.396, "ankle_m": [0, 0, 0.118]}
    sweep = {"prescription": {"kind": "knee-extension", "from_deg": 90, "to_deg": 80, "patient": leg}}
    base = {"exercise": sweep, "reach": sweep, "patient": {"height_m": 1.75}}
    given = 0
    for q, entry in doc.items():
        props = entry["request"]["properties"]
        assert props, q
        assert set(entry["request"].get("required", [])) == set(base.get(q, {})), q
        for field, p in props.items():
            if "default" not in p:
                continue
            # The field given as a keyword is the request's: nothing restated, nothing dropped.
            r = pkm.request(q, **{**base.get(q, {}), field: p["default"]})
            assert r.get(field) == p["default"] or (p["default"] is None and field not in r), (q, field)
            given += 1
        with pytest.raises(ValueError, match="no_such_field"):
            pkm.request(q, **base.get(q, {}), no_such_field=1)
    assert given >= 75  # of the 16 questions, every field with a default


def test_ask_answers_what_the_cli_prints_and_names_a_bad_field_by_its_path():
    answer = pkm.ask("check", model={"geometry": "cf1"}, exercise={"name": "tr1"})
    cli = cli_json("check", "tr1", "--geometry", "cf1", "--json")
    assert without_times(answer) == without_times(cli)
    assert answer["usable"] is True and answer["verdict"] == cli["verdict"]
    with pytest.raises(ValueError, match=r"limits\.tolerance"):
        pkm.ask("check", exercise={"name": "tr1"}, limits={"tolerance": "x"})
    with pytest.raises(ValueError, match="not a question"):
        pkm.ask("nope")
    # The same request, the CLI's --print-request.
    printed = cli_json("check", "tr1", "--geometry", "cf1", "--print-request")
    assert pkm.request("check", **printed) == printed
    # A number JSON cannot hold is named by its path, not by a column of a text never written.
    with pytest.raises(ValueError, match=r"^model\.set\.R: nan is not a finite number"):
        pkm.ask("check", exercise={"name": "tr1"}, model={"set": {"R": float("nan")}})
    with pytest.raises(ValueError, match=r"^load\.force\[0\]: inf is not a finite number"):
        pkm.request("check", exercise={"name": "tr1"}, load={"force": [float("inf"), 0, 0]})
    with pytest.raises(ValueError, match=r"^pose\[2\]: an integer of 401 digits"):
        pkm.ask("pose", pose=[0, 0.7, 10**400, 0])
    # The typed forms of the model: joint limits in degrees and layout changes in m and rad.
    typed = pkm.ask("check", exercise={"name": "tr1"},
                    model={"joint_limits": [40, 40, 40, 80], "set": {"R": 0.3}})
    text = cli_json("check", "tr1", "--joint-limits", "40,40,40,80", "--set", "R=0.3", "--json")
    assert without_times(typed) == without_times(text)


def test_ctrl_c_stops_its_own_call_and_not_another_threads(robot):
    import signal
    import threading

    other = {}

    def check_beside():
        time.sleep(0.2)
        other["answer"] = pkm.ask("check", model={"geometry": "cf1"}, exercise={"name": "tr1"},
                                  builds=400, limits={"tolerance": [1, 0.5]})

    beside = threading.Thread(target=check_beside)
    timer = threading.Timer(0.6, lambda: os.kill(os.getpid(), signal.SIGINT))
    beside.start()
    timer.start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        pkm.ask("study")  # about 10 s when left to run
    assert time.perf_counter() - start < 4.0
    beside.join()
    # The check running beside the cancelled study was not stopped with it.
    assert other["answer"]["usable"] in (True, False)
    assert other["answer"]["tolerance"]["builds_checked"] >= 400
