"""Smoothing stage: a CasADi NLP warm-started from the coarse path (docs/architecture.md)."""

from .pieces import samples_from_nodes
from .smoother import RefineOptions, RefineOutcome, refine

__all__ = ["RefineOptions", "RefineOutcome", "refine", "samples_from_nodes"]
