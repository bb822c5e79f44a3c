"""Ground-station errors, all under the contract's TrisarError root.

Tree::

    TrisarError                      (trisar_fleet.contract.errors)
    └── GcsError
        ├── ScenarioError(path, field, line)   a mission file is malformed
        ├── LinkError                          a MAVLink vehicle link failed
        │   ├── ConnectTimeout                 no heartbeat in time
        │   ├── CommandTimeout                 no COMMAND_ACK / PARAM_VALUE in time
        │   ├── CommandRejected(command, result, reason)
        │   ├── MissionTimeout                 a mission-protocol transfer went unanswered
        │   ├── MissionRejected(operation, result)   MISSION_ACK with an error
        │   └── NavigationTimeout              a goto or a mission did not get there in time
        └── ClockStalled(tick, missing_ids)    lockstep vehicles did not answer a tick
"""

from __future__ import annotations

from trisar_fleet.contract.errors import TrisarError


class GcsError(TrisarError):
    """Anything the ground station raises on purpose."""


class ScenarioError(GcsError):
    """A mission file is malformed: names the file, the field and, where known, the line."""

    def __init__(self, path: str, field: str, message: str, line: int | None = None) -> None:
        where = f"{path}:{line}" if line is not None else path
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")
        self.path = path
        self.field = field
        self.line = line


class LinkError(GcsError):
    """A MAVLink link to a vehicle failed."""


class ConnectTimeout(LinkError):
    """No heartbeat arrived from a vehicle within the wait."""


class CommandTimeout(LinkError):
    """A vehicle did not answer a command (COMMAND_ACK) or a PARAM_SET within the wait."""


class CommandRejected(LinkError):
    """A vehicle answered a command with a non-accepted COMMAND_ACK."""

    def __init__(self, command: str, result: str, reason: str = "") -> None:
        text = f"{command} rejected: {result}"
        super().__init__(f"{text} ({reason})" if reason else text)
        self.command = command
        self.result = result
        self.reason = reason


class MissionTimeout(LinkError):
    """A mission-protocol transfer (upload, download, clear) got no answer after its retries."""


class MissionRejected(LinkError):
    """The vehicle ended a mission-protocol transfer with a MISSION_ACK other than ACCEPTED."""

    def __init__(self, operation: str, result: str) -> None:
        super().__init__(f"{operation} refused by the vehicle: {result}")
        self.operation = operation
        self.result = result


class NavigationTimeout(LinkError):
    """A goto, a mission item or a mission's end was not reached within the wait."""


class ClockStalled(GcsError):
    """Lockstep vehicles did not publish their state for a tick within the bound."""

    def __init__(self, tick: int, missing_ids: list[int]) -> None:
        super().__init__(f"lockstep tick {tick}: no state from vehicles {missing_ids}")
        self.tick = tick
        self.missing_ids = missing_ids
