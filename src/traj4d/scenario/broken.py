"""The one exception a rule broken while building a scenario raises (pass 3 of loading)."""

from __future__ import annotations


class _Rule(Exception):
    """A rule broken inside the builder; carries the field path."""

    def __init__(self, field: str, rule: str) -> None:
        super().__init__(f"{field}: {rule}")
        self.field = field
        self.rule = rule
