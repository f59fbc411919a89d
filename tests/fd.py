"""Central-difference helpers shared by the tests: one step rule and one
tolerance for every finite-difference check (Crocoddyl-style step)."""
import numpy as np

EPS = np.finfo(float).eps
#: the error a central difference may leave, relative to max(1, |row|)
FD_TOL = 1e-6


def step(x):
    """Central-difference step for each entry of x: 10 sqrt(2 eps) max(1, |x|) (about 2e-7)."""
    return np.sqrt(2 * EPS) * np.maximum(1.0, np.abs(np.asarray(x, float))) * 10


def jac_fd(fun, x):
    """Central-difference Jacobian of fun at x; returns (m, n)."""
    x = np.asarray(x, float)
    cols = []
    h = step(x)
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h[i]
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * h[i]))
    return np.array(cols).T


def assert_close(A, B, rtol=1e-5, atol=1e-6, what=""):
    A, B = np.asarray(A), np.asarray(B)
    scale = max(1.0, np.abs(B).max())
    err = np.abs(A - B).max() if A.size else 0.0
    assert err <= atol + rtol * scale, f"{what}: max error {err:.3e} (scale {scale:.3e})"
