"""The format's fixed numbers: its version, each unit system's g, and the loader's limits.

The limits refuse, before anything is allocated, a grid this machine cannot hold
and a document that would take long to even look at.
"""

from __future__ import annotations

import math

FORMAT_VERSION = 1
GRAVITY = {"ft": 32.174, "m": 9.80665}
_DEG = math.pi / 180.0

#: The grid that fits this machine (refused before anything is allocated).
MAX_SPATIAL_POINTS = 20_000_000
MAX_TIME_INTERVALS = 100_000
MAX_DEPTH = 8
MAX_STATES = 2_000_000_000
#: Guards against documents that would take long to even look at.
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_DOCUMENT_NODES = 1_000_000
#: Speed fields are checked at the grid points; above this many, at a regular
#: subset that keeps the corners. Moving sizes: at up to this many times.
_MAX_FIELD_SAMPLES = 1_000_000
_MAX_TIME_SAMPLES = 400_001

_TOL = 1e-9
