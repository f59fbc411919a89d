"""The hybrid NLP (Sec. III-IV of the paper): layout, constraint blocks, problem."""
from .settings import Settings
from .layout import Layout
from .problem import GaitNLP

__all__ = ["Settings", "Layout", "GaitNLP"]
