import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

#: node counts of the shared gait: the paper's. Coarser meshes do not pass verify's forward
#: simulation (an interval simulated from its first knot ends 0.025-0.08 rad from its last
#: at 15 nodes per domain and fewer).
FIXTURE_NODES = (21, 21, 21, 5)
#: guess seeds tried in turn for the shared gait (the first that converges and verifies):
#: fast converging seeds of flat seeds 0-19 on the machine of benchmarks/README.md
FIXTURE_SEEDS = (5, 3, 17)


@pytest.fixture(scope="session")
def gait():
    """A converged, verified flat gait at the paper's nodes, shared by the test modules."""
    from amber_opt import Flat, solve_gait, verify
    tried = []
    for seed in FIXTURE_SEEDS:
        g = solve_gait(Flat(), seed=seed, nodes=FIXTURE_NODES)
        if g.success and verify(g).ok:
            return g
        tried.append(f"seed {seed}: {g.status}")
    pytest.fail("no fixture gait: " + "; ".join(tried))


@pytest.fixture(scope="session")
def gait_file(gait, tmp_path_factory):
    return gait.save(tmp_path_factory.mktemp("gait") / "flat.npz")
