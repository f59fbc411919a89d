import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

SMALL = (9, 9, 9, 3)     # a converged, verified gait: seed 3 converges and verifies here (measured, 0.10.0 defaults;
#                          seeds 0, 1, 3, 4, 5, 7 converge and verify, seeds 2 and 6 reach the cap; under 0.9.0 seeds
#                          0-5 and 7 converged; from seed 3 the (13, 13, 13, 5) problem converged in 109 under 0.9.0)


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
