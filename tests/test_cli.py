"""The amber-opt command line, in subprocesses."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "amber_opt.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_summary():
    r = run("summary")
    assert r.returncode == 0 and "33.400 kg" in r.stdout and "0.8636 m" in r.stdout


def test_solve_writes_gait_and_plot(tmp_path):
    out, png = tmp_path / "g.npz", tmp_path / "g.png"
    r = run("solve", "--terrain", "flat", "--seed", "0", "--nodes", "9,9,9,3", "--out", str(out), "--plot", str(png))
    assert r.returncode == 0, r.stdout + r.stderr
    assert out.exists() and "COT" in r.stdout and png.stat().st_size > 5000


def test_solve_failure_exit_1(tmp_path):
    out = tmp_path / "g.npz"
    r = run("solve", "--nodes", "5,5,5,3", "--out", str(out), "--ipopt", "max_iter=3")
    assert r.returncode == 1 and out.exists() and "not converged" in r.stdout


@pytest.mark.parametrize("kind", ["overview", "joints", "phase", "tiles", "forces"])
def test_plot_kinds(gait_file, tmp_path, kind):
    out = tmp_path / f"{kind}.png"
    r = run("plot", str(gait_file), "--out", str(out), "--kind", kind)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 5000


def test_animate_export_check(gait_file, tmp_path):
    gif = tmp_path / "walk.gif"
    r = run("animate", str(gait_file), "--out", str(gif), "--steps", "2", "--fps", "8")
    assert r.returncode == 0, r.stderr
    assert gif.read_bytes()[:3] == b"GIF"
    for name in ("g.csv", "g.json"):
        r = run("export", str(gait_file), "--out", str(tmp_path / name), "--rate", "200")
        assert r.returncode == 0, r.stderr
        assert (tmp_path / name).stat().st_size > 1000
    r = run("check", str(gait_file))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "dynamics residual" in r.stdout and "all checks passed" in r.stdout


def test_sweep_and_histogram(tmp_path):
    store = tmp_path / "runs"
    r = run("sweep", "--terrain", "flat", "--n", "2", "--store", str(store), "--nodes", "5,5,5,3",
            "--ipopt", "max_iter=40", "--workers", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "sweep of Flat()" in r.stdout and len(list(store.glob("run_*.npz"))) == 2
    r = run("sweep", "--terrain", "flat", "--n", "3", "--store", str(store), "--nodes", "5,5,5,3",
            "--ipopt", "max_iter=40", "--workers", "1")
    assert r.returncode == 0 and "1 solved now" in r.stdout
    assert r.stderr.replace("\r", "\n").count("100%") == 1, r.stderr   # the final progress line, once
    r = run("sweep", "--terrain", "flat", "--n", "3", "--store", str(store), "--nodes", "5,5,5,3",
            "--ipopt", "max_iter=40", "--quiet")
    assert r.returncode == 0 and "0 solved now" in r.stdout
    png = tmp_path / "h.png"
    r = run("plot", str(store), "--out", str(png), "--kind", "histogram")
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 5000


def test_table2_small(tmp_path):
    store = tmp_path / "t2"
    r = run("table2", "--seeds", "1", "--terrains", "flat", "ramp:0.1", "--nodes", "5,5,5,3", "--store", str(store),
            "--quiet", "--set", "d_min=0.5", "--ipopt", "max_iter=200", "--plot", str(tmp_path / "fig6.png"))
    assert r.returncode == 0, r.stderr
    assert "flat" in r.stdout and "ramp:0.1" in r.stdout and "paper" in r.stdout
    assert (tmp_path / "fig6.png").exists()


def test_solve_walk_preset_records_its_cap(tmp_path):
    """solve --preset walk: the gait's settings carry the toe-roll cap (a short solve; its status is not the point)."""
    from amber_opt import GaitResult
    from amber_opt.presets import WALK_TOE_ROLL_MAX
    out = tmp_path / "g.npz"
    r = run("solve", "--preset", "walk", "--nodes", "5,5,5,3", "--ipopt", "max_iter=5", "--out", str(out))
    assert r.returncode in (0, 1) and out.exists(), r.stdout + r.stderr
    g = GaitResult.load(out)
    assert g.settings["toe_roll_max"] == WALK_TOE_ROLL_MAX and g.settings["hip_speed_min"] == 0.3
    assert g.stats["preset"] == "walk"


def test_table2_preset_and_simulate(tmp_path):
    """table2 --preset paper --simulate N: stores under the preset, rows among walking gaits, a walked column."""
    r = run("table2", "--seeds", "1", "--terrains", "flat", "--nodes", "5,5,5,3", "--store", str(tmp_path / "t2p"),
            "--quiet", "--preset", "paper", "--simulate", "1", "--ipopt", "max_iter=200")
    assert r.returncode == 0, r.stderr
    assert "walked 1 steps in MuJoCo" in r.stdout and "| walked" in r.stdout
    import json
    params = json.loads((tmp_path / "t2p" / "flat" / "sweep.json").read_text())
    assert params["preset"] == "paper" and params["simulate"] == 1
    assert params["settings"]["fixed_durations"] == [0.5415, 0.5415, 0.266, 3e-05]


@pytest.mark.parametrize("args, word", [
    (["solve", "--terrain", "moon"], "--terrain"),
    (["solve", "--terrain", "ramp:abc"], "--terrain"),
    (["solve", "--terrain", "stairs:0.1,x"], "--terrain"),
    (["solve", "--nodes", "4,5,5,3"], "--nodes:"),
    (["solve", "--seed", "-1"], "--seed"),
    (["solve", "--mass", "-3"], "--mass"),
    (["solve", "--init", "/no/such/gait.npz"], "--init"),
    (["sweep", "--workers", "0", "--store", "/tmp/amber_opt_bad_sweep"], "--workers"),
    (["sweep", "--store", "README.md"], "--store"),
    (["sweep", "--simulate", "-2", "--store", "/tmp/amber_opt_bad_sweep"], "--simulate"),
    (["solve", "--preset", "papr"], "--preset"),
    (["solve", "--robot", "README.md"], "--robot: 'README.md' is not a JSON robot description"),
    (["sweep", "--robot", "/no/such/robot.json", "--store", "/tmp/amber_opt_bad_sweep"], "--robot: no such file"),
    (["solve", "--preset", "paper", "--terrain", "ramp:0.05"], "preset"),
    (["table2", "--seeds", "0"], "--seeds"),
    (["animate", "/no/such/gait.npz", "--out", "x.gif", "--fps", "0"], "--fps"),
    (["solve", "--nodes", "a,b"], "--nodes"),
    (["solve", "--out", "/no/such/dir/g.npz"], "--out"),
    (["solve", "--out", "/proc/g.npz"], "--out"),
    (["solve", "--plot", "g.bmp"], "--plot"),
    (["solve", "--set", "mu=-1"], "mu"),
    (["sweep", "--terrain", "flat", "--n", "0", "--store", "/tmp/amber_opt_bad_sweep"], "--n"),
    (["plot", "/no/such/gait.npz", "--out", "x.png"], "path:"),
    (["plot", "README.md", "--out", "x.png"], "path: 'README.md' is not a gait file written by amber_opt"),
    (["check", "README.md"], "gait: 'README.md' is not a gait file written by amber_opt"),
    (["animate", "/no/such/gait.npz", "--out", "x.gif"], "gait"),
    (["export", "/no/such/gait.npz", "--out", "x.csv"], "gait"),
    (["check", "/no/such/gait.npz"], "gait"),
    (["table2", "--terrains", "moon"], "--terrains:"),
    (["frobnicate"], "invalid choice"),
    (["solve", "--nodes", "99999,9,9,3"], "--nodes: at most"),
    (["solve", "--out", "tests"], "--out: 'tests' is a directory"),
    (["solve", "--ipopt", "max_iter=-5"], "--ipopt: max_iter: expected an integer >= 0"),
    (["solve", "--max-iter", "-5"], "--max-iter"),
    (["simulate", "/no/such/gait.npz"], "gait: no such file"),
    (["simulate", "README.md", "--steps", "0"], "--steps"),
    (["solve", "--speed", "-1"], "--speed"),
    (["solve", "--speed", "0.5", "--speed-tol", "0.6"], "speed_tol: expected a speed band in [0, 0.5)"),
    (["sweep", "--speed", "0.5", "--set", "speed=0.6", "--store", "/tmp/amber_opt_bad_sweep"],
     "--speed: speed is also given in --set"),
    (["library", "pick", "README.md", "--terrain", "moon", "--speed", "1"], "--terrain:"),
    (["library", "build", "--terrains", "flat", "moon", "--speeds", "1", "--store", "/tmp/amber_opt_bad_lib"],
     "--terrains:"),
    (["library", "show", "README.md"], "library: 'README.md' is not a gait library"),
    (["library", "course", "README.md", "--speed", "1", "--course", "flat:x"], "--course: expected TERRAIN:STEPS"),
    (["library", "course", "README.md", "--speed", "1", "--course", "moon:2"], "--course:"),
    (["library", "course", "README.md", "--speed", "1", "--course", "flat:2", "--gif", "w.mp4"], "--gif"),
])
def test_bad_input_exit_2(args, word):
    r = run(*args)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and r.stderr.startswith("amber-opt: error:") and word in r.stderr


def test_export_rate_beyond_the_cap_is_refused_at_once(gait_file, tmp_path):
    r = run("export", str(gait_file), "--out", str(tmp_path / "g.csv"), "--rate", "1e9", timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("amber-opt: error: --rate:") and "Traceback" not in r.stderr


def test_a_closed_pipe_ends_quietly(gait_file):
    p = subprocess.run(f"{sys.executable} -m amber_opt.cli check {gait_file} | head -1", shell=True,
                       capture_output=True, text=True, timeout=120)
    assert p.stdout.count("\n") == 1 and "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr, p.stderr


def test_simulate_says_whether_a_gait_walks(gait_file):
    pytest.importorskip("mujoco")
    r = run("simulate", str(gait_file), "--steps", "2")
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr
    line = r.stdout.strip().splitlines()[0]
    assert line.startswith("walks: 2 of 2 steps" if r.returncode == 0 else "falls:"), r.stdout


def test_library_course_walks_a_short_course(gait, tmp_path):
    """A two-section course from a one-entry library file (the fixture gait on flat ground);
    a terrain the library lacks is refused naming --course."""
    pytest.importorskip("mujoco")
    from amber_opt import Flat
    from amber_opt.library import GaitLibrary, LibraryEntry
    entries = [LibraryEntry(terrain=repr(Flat()), speed=round(gait.speed, 3), status="Solve_Succeeded", success=True,
                            verified=True, cot_motion=gait.cot_motion, iterations=1, solve_time=1.0, start="",
                            gait=gait)]
    GaitLibrary([Flat()], [round(gait.speed, 3)], entries).save(tmp_path / "lib.npz")
    r = run("library", "course", str(tmp_path / "lib.npz"), "--speed", "0.8", "--course", "flat:2", "flat:1",
            "--transition", "switch", "--gif", str(tmp_path / "c.gif"), timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "course of 3 steps: completed" in r.stdout and (tmp_path / "c.gif").stat().st_size > 10000
    r = run("library", "course", str(tmp_path / "lib.npz"), "--speed", "0.8", "--course", "ramp:0.05:2")
    assert r.returncode == 2 and "--course: the library has no usable entry on Ramp(0.05)" in r.stderr


def test_bad_output_of_file_commands(gait_file, tmp_path):
    for args in (["export", str(gait_file), "--out", str(tmp_path / "g.txt")],
                 ["animate", str(gait_file), "--out", str(tmp_path / "w.mp4")],
                 ["plot", str(gait_file), "--out", "/no/such/dir/x.png"]):
        r = run(*args)
        assert r.returncode == 2 and "--out" in r.stderr and "Traceback" not in r.stderr


def test_help_on_every_subcommand():
    from amber_opt.cli import build_parser
    for cmd in ("solve", "sweep", "table2", "plot", "animate", "export", "check", "simulate", "summary"):
        r = run(cmd, "--help")
        assert r.returncode == 0 and "example" in r.stdout, cmd
    # every option of every subcommand has help text
    sub = next(a for a in build_parser()._actions if a.dest == "cmd")
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings and a.dest != "help":
                assert a.help, f"{name} {a.option_strings[0]} has no help"


def test_a_bad_ipopt_option_is_one_line_and_ipopt_says_nothing():
    r = run("solve", "--nodes", "5,5,5,3", "--ipopt", "foo_bar=1", "--quiet", "--out", "/tmp/amber_opt_unused.npz")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert r.stderr.startswith("amber-opt: error: --ipopt:") and "foo_bar" in r.stderr


def test_not_pickle_advice_for_foreign_files(tmp_path):
    (tmp_path / "x.npz").write_text("hello")
    r = run("check", str(tmp_path / "x.npz"))
    assert r.returncode == 2 and "allow_pickle" not in r.stderr and "not a gait file" in r.stderr


def test_export_of_unconverged_gait_warns(tmp_path):
    g = tmp_path / "g.npz"
    r = run("solve", "--nodes", "5,5,5,3", "--ipopt", "max_iter=5", "--out", str(g), "--quiet")
    assert r.returncode == 1 and g.exists()
    out = tmp_path / "g.csv"
    r = run("export", str(g), "--out", str(out))
    assert r.returncode == 0 and "did not converge" in r.stderr
    assert "# converged: False" in out.read_text()


def test_solve_another_robot_from_a_json_file(tmp_path):
    """--robot: a URDF robot from a JSON description (here AMBER 3's URDF, models/amber3_robot.json);
    the gait records it, so it rebuilds; a description lacking a field names it."""
    out = tmp_path / "g.npz"
    r = run("solve", "--robot", str(ROOT / "models" / "amber3_robot.json"), "--mass", "30", "--nodes", "3,3,3,3",
            "--ipopt", "max_iter=5", "--out", str(out), "--quiet")
    assert r.returncode in (0, 1), r.stderr
    from amber_opt import GaitResult
    g = GaitResult.load(out)
    assert g.robot_spec["loader"] == "urdf" and g.robot().total_mass == pytest.approx(30.0)
    bad = tmp_path / "bad.json"
    bad.write_text('{"urdf": "x.urdf"}')
    r = run("solve", "--robot", str(bad))
    assert r.returncode == 2 and "--robot" in r.stderr and "contact_frames" in r.stderr
