"""Experiment grids (many runs as Ray tasks), result tables and the paper's plots."""

from .grid import GRIDS, GridRun, paper_grid
from .results import collect, load_run, results_table

__all__ = ["GRIDS", "GridRun", "collect", "load_run", "paper_grid", "results_table"]
