"""The MAVLink UDP port convention, ArduPilot's and PX4's SITL port maps.

Vehicle instance i (0-based) has system id i + 1. It sends its MAVLink 2 stream to the ground
station at HOST:(base + 10 * i) when ArduCopter-like (base 14550, as `sim_vehicle.py -I i` does)
and HOST:(base + i) when PX4-like (base 14540, PX4 SITL's offboard/API link). A client listens
there (`udpin:`) and its replies go back to the vehicle's source port.
"""

from __future__ import annotations

from trisar_fleet.contract.personality import Personality

ARDUCOPTER_PORT_BASE = 14550
ARDUCOPTER_PORT_STRIDE = 10
PX4_PORT_BASE = 14540
PX4_PORT_STRIDE = 1
DEFAULT_MAVLINK_HOST = "127.0.0.1"


def default_port_base(personality: Personality) -> int:
    """Return the first instance's GCS port for a personality."""
    return ARDUCOPTER_PORT_BASE if personality is Personality.ARDUCOPTER else PX4_PORT_BASE


def port_stride(personality: Personality) -> int:
    """Return how far apart consecutive instances' ports are."""
    return ARDUCOPTER_PORT_STRIDE if personality is Personality.ARDUCOPTER else PX4_PORT_STRIDE


def gcs_port(personality: Personality, instance: int, base: int | None = None) -> int:
    """Return the UDP port instance `instance` (0-based) sends its MAVLink stream to."""
    if instance < 0:
        raise ValueError(f"instance = {instance} must be >= 0")
    first = default_port_base(personality) if base is None else base
    port = first + port_stride(personality) * instance
    if not 1 <= port <= 65535:
        raise ValueError(f"instance {instance} from base {first} gives port {port}, not a port")
    return port


def system_id(instance: int) -> int:
    """Return the MAVLink system id of instance `instance` (0-based)."""
    if not 0 <= instance <= 253:
        raise ValueError(f"instance = {instance} must be in [0, 253] for a MAVLink system id")
    return instance + 1
