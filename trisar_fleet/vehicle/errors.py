"""Errors the vehicle raises on purpose (a refused command is a result, not an error).

Tree::

    TrisarError                      (trisar_fleet.contract.errors)
    └── VehicleError                 anything wrong inside one simulated vehicle
        ├── FdmError                 the JSBSim model would not load or initialise
        └── ParamError               unknown parameter name or a value outside its range
"""

from __future__ import annotations

from trisar_fleet.contract.errors import TrisarError


class VehicleError(TrisarError):
    """Something inside one simulated vehicle went wrong."""


class FdmError(VehicleError):
    """The JSBSim model could not be loaded or initialised; the message names the file."""


class ParamError(VehicleError):
    """A parameter name is unknown or its value is not allowed."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(f"parameter {name}: {message}")
        self.name = name
