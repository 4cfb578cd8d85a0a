"""Fleets: many vehicles over one world, planned around one another with separation.

``load_fleet`` reads a fleet file (``spec.py``), ``plan_fleet`` plans it
(``plan.py``), ``write_fleet``/``read_fleet_result`` keep the result
(``record.py``) and ``verify_fleet`` checks one independently (``check.py``).
"""

from __future__ import annotations

from .check import verify_fleet
from .plan import FleetResult, plan_fleet
from .record import FleetRecord, fleet_to_json, read_fleet_result, write_fleet
from .spec import Fleet, FleetVehicle, load_fleet

__all__ = ["Fleet", "FleetRecord", "FleetResult", "FleetVehicle", "fleet_to_json",
           "load_fleet", "plan_fleet", "read_fleet_result", "verify_fleet", "write_fleet"]
