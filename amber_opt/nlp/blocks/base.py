"""The block protocol and a pattern helper."""
from __future__ import annotations

import numpy as np

INF = np.inf


class Block:
    """One family of constraint rows (one equation of the paper).

    A block declares at construction its number of rows and its sparsity
    pattern (``jr`` local rows, ``jc`` global columns, unique pairs); it
    answers

    * ``bounds(schedule, settings) -> (cl, cu)``: its row bounds, read from the
      compiled contact schedule where the contact mode matters (Eqs. 13-15);
      by default the constant ``cl, cu`` set at construction;
    * ``scale(weight) -> (rows,)``: the typical size of each row, for IPOPT's
      user scaling (default 1); ``weight`` is m g;
    * ``values(E)`` and ``jac(E)`` from the evaluation data ``E``
      (:class:`~amber_opt.nlp.evaluation.EvalData`), the Jacobian in the
      order of its pattern.
    """

    name = "block"
    equation = ""
    rows = 0

    def pattern(self):
        return self.jr, self.jc

    def bounds(self, schedule, settings):
        return self.cl.copy(), self.cu.copy()

    def scale(self, weight):
        return np.ones(self.rows)

    def values(self, E) -> np.ndarray:
        raise NotImplementedError

    def jac(self, E) -> np.ndarray:
        raise NotImplementedError


def _grid(nodes_off, rows_per_node, r_loc, c_loc):
    """Repeat a per-node pattern over nodes: rows g*rows_per_node + r, cols off_g + c."""
    G = len(nodes_off)
    jr = (np.arange(G)[:, None] * rows_per_node + r_loc[None, :]).ravel()
    jc = (np.asarray(nodes_off)[:, None] + c_loc[None, :]).ravel()
    return jr, jc
