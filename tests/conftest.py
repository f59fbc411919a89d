import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

SMALL = (9, 9, 9, 3)     # a converged, verified gait: seed 6 converges here in ~370 iterations (measured)


@pytest.fixture(scope="session")
def gait():
    """A converged flat gait at small node counts, shared by the test modules."""
    from amber_opt import Flat, solve_gait
    g = solve_gait(Flat(), seed=6, nodes=SMALL, ipopt_options=dict(max_wall_time=120.0))
    assert g.success, g.summary()
    return g


@pytest.fixture(scope="session")
def gait_file(gait, tmp_path_factory):
    return gait.save(tmp_path_factory.mktemp("gait") / "flat.npz")
