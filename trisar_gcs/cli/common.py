"""Command-line value types of the ground-side commands (the shared ones: contract/argtypes.py)."""

from __future__ import annotations

from trisar_fleet.contract.argtypes import argtype
from trisar_gcs.links.transport import MavlinkUrl


def _mavlink_url(text: str) -> str:
    return str(MavlinkUrl.parse(text))


mavlink_url = argtype(_mavlink_url, "MAVLink URL")
