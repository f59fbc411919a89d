"""The amber-opt command line, in subprocesses."""
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "amber_opt.cli", *args], capture_output=True, text=True, timeout=300)


def test_summary():
    r = run("summary")
    assert r.returncode == 0 and "33.400 kg" in r.stdout and "0.8636 m" in r.stdout


def test_solve_writes_gait(tmp_path):
    out = tmp_path / "g.npz"
    r = run("solve", "--terrain", "flat", "--seed", "1", "--nodes", "9,9,9,3", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    assert out.exists() and "COT" in r.stdout


def test_solve_failure_exit_1(tmp_path):
    out = tmp_path / "g.npz"
    r = run("solve", "--nodes", "5,5,5,3", "--out", str(out), "--ipopt", "max_iter=3")
    assert r.returncode == 1 and out.exists() and "not converged" in r.stdout


@pytest.mark.parametrize("args, word", [
    (["solve", "--terrain", "moon"], "--terrain"),
    (["solve", "--terrain", "ramp:abc"], "--terrain"),
    (["solve", "--nodes", "4,5,5,3"], "nodes"),
    (["solve", "--nodes", "a,b"], "--nodes"),
    (["solve", "--out", "/no/such/dir/g.npz"], "--out"),
    (["solve", "--set", "mu=-1"], "mu"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_exit_2(args, word):
    r = run(*args)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and r.stderr.startswith("amber-opt: error:") and word in r.stderr
