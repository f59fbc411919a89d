"""The paper's study: Table II (seven terrains) from seeded multi-start sweeps.

The public import path of :mod:`amber_opt.experiments.study`.
"""
from .experiments.study import PAPER, format_table2, slug, table2, trends  # noqa: F401

__all__ = ["table2", "format_table2", "trends", "slug", "PAPER"]
