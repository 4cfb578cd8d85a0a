"""Smoothing stage: a CasADi NLP warm-started from the coarse path (DESIGN.md, refine/)."""

from .smoother import RefineOptions, RefineOutcome, refine, samples_from_nodes

__all__ = ["RefineOptions", "RefineOutcome", "refine", "samples_from_nodes"]
