"""The error tree of traj4d.

The command line maps these to exit codes: ``InputError`` (bad input: a
scenario or result file, or an argument) gives 2. A failure inside a stage is
not an error raised to the caller but a Result with status ``error`` (exit 3).
Nothing here imports the rest of the package, so every module may raise them.
"""

from __future__ import annotations


class Traj4dError(Exception):
    """Base of every error traj4d raises on purpose."""


class InputError(Traj4dError):
    """Bad input: a file, a field and the rule it breaks, in one line.

    ``str(error)`` is the line the command line prints, e.g.
    ``scen.yaml: obstacles[3].semi_axes[1]: must be > 0 (got -5)``.
    """

    def __init__(self, file: str, field: str, rule: str) -> None:
        self.file = file
        self.field = field
        self.rule = rule
        where = f"{file}: {field}" if field else file
        super().__init__(f"{where}: {rule}")


class ScenarioError(InputError):
    """A scenario file breaks a rule of docs/scenario-format.md."""


class FleetError(InputError):
    """A fleet file, or a fleet result, breaks a rule of docs/fleet-format.md."""


class ResultFormatError(InputError):
    """A result file breaks a rule of docs/result-format.md."""


class ExpressionError(Traj4dError):
    """An expression string is not in the whitelist grammar.

    Carries only the rule; the scenario loader adds the file and field path.
    """


class FieldRuleError(ValueError):
    """A value object's rule broken: ``field`` and ``rule`` as in :class:`InputError`,
    without the file (the scenario loader adds it)."""

    def __init__(self, field: str, rule: str) -> None:
        self.field = field
        self.rule = rule
        super().__init__(f"{field}: {rule}")


class ArgumentError(InputError, ValueError):
    """A bad argument of ``plan()``, the Planner or the command line.

    A ``ValueError`` too, as Python callers expect; ``str(error)`` names the
    argument and the rule, e.g. ``weight: must be a finite number > 0 (got inf)``.
    """

    def __init__(self, argument: str, rule: str) -> None:
        super().__init__(argument, "", rule)
