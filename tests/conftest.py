import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

SMALL = (9, 9, 9, 3)     # a converged, verified gait: seed 3 converges here in 248 iterations (measured, 0.9.0 defaults;
#                          seeds 0-5 and 7 converge and verify, seed 6, the seed before 0.9.0, reaches the cap;
#                          from seed 3 the (13, 13, 13, 5) problem converges in 109, from seed 0 it reaches the cap)


@pytest.fixture(scope="session")
def gait():
    """A converged flat gait at small node counts, shared by the test modules."""
    from amber_opt import Flat, solve_gait
    g = solve_gait(Flat(), seed=3, nodes=SMALL, ipopt_options=dict(max_wall_time=120.0))
    assert g.success, g.summary()
    return g


@pytest.fixture(scope="session")
def gait_file(gait, tmp_path_factory):
    return gait.save(tmp_path_factory.mktemp("gait") / "flat.npz")
