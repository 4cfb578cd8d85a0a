"""``python -m traj4d`` runs the command line."""

from .cli import main

raise SystemExit(main())
