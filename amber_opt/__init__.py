"""amber_opt: hybrid trajectory optimisation of walking gaits for planar bipeds.

Reproduces Chao & Hur, "Generalized Contact Constraints of Hybrid Trajectory
Optimization for Different Terrains and Analysis of Sensitivity to Randomized
Initial Guesses", on the AMBER 3 model.
"""
from .machine import pin_blas_kernels

pin_blas_kernels()   # before numpy and the solver load their OpenBLAS: one seed, one path (amber_opt.machine)

from .model import RobotModel, Relabel, load_amber3  # noqa: E402
from .terms import NodeTerms  # noqa: E402

from ._version import __version__  # noqa: E402

__all__ = ["RobotModel", "Relabel", "load_amber3", "NodeTerms", "__version__"]

from .terrain import Course, Flat, Ramp, Stairs, Terrain  # noqa: E402
from .nlp import GaitNLP  # noqa: E402
from .solve import GaitResult, solve_gait  # noqa: E402
from .transition import solve_transition  # noqa: E402
from .verify import verify  # noqa: E402

__all__ += ["Flat", "Ramp", "Stairs", "Course", "Terrain", "GaitNLP", "GaitResult", "solve_gait", "solve_transition",
            "verify"]
from .sweep import SweepResult, load_sweep, sweep  # noqa: E402

__all__ += ["sweep", "SweepResult", "load_sweep"]


def __getattr__(name):
    """Submodules with heavy imports load on first use: ``amber_opt.plots``, ``amber_opt.simulate``."""
    import importlib
    if name in ("plots", "sim", "export", "study"):
        return importlib.import_module(f".{name}", __name__)
    if name in ("simulate", "SimulationResult", "check_agreement", "simulate_course"):  # MuJoCo loads on first use
        return getattr(importlib.import_module(".sim", __name__), name)
    raise AttributeError(f"module 'amber_opt' has no attribute {name!r}")
