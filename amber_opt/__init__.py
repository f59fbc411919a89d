"""amber_opt: hybrid trajectory optimisation of walking gaits for planar bipeds.

Reproduces Chao & Hur, "Generalized Contact Constraints of Hybrid Trajectory
Optimization for Different Terrains and Analysis of Sensitivity to Randomized
Initial Guesses", on the AMBER 3 model.
"""
from .model import RobotModel, Relabel, load_amber3
from .terms import NodeTerms

__version__ = "0.1.0"

__all__ = ["RobotModel", "Relabel", "load_amber3", "NodeTerms", "__version__"]
