"""Simulation-control messages on trisar/<fleet>/sim/: the lockstep clock, resets, wind.

Lockstep, per 10 Hz control step k (docs/architecture.md#time): the ground station sends each
vehicle its setpoint over MAVLink, then publishes ClockTick k naming, per vehicle id, the MAVLink
header sequence number (0-255) of the last SET_POSITION_TARGET_* it sent that vehicle, or nothing
for a vehicle it sent none; the vehicle waits (bounded) until it holds that setpoint, advances its
physics to `t_next_s`, and publishes its state with `tick = k`. A real autopilot has none of this,
and no vehicle-control path may depend on it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from trisar_fleet.contract import _json_wire as wire
from trisar_fleet.contract.errors import ContractError
from trisar_fleet.contract.frames import Vec3

SIMCONTROL_SCHEMA_VERSION = 1


@dataclass(frozen=True, slots=True)
class ClockTick:
    """Advance to t_next_s once holding the named setpoints."""

    tick: int
    t_next_s: float
    setpoint_seqs: dict[int, int] = field(default_factory=dict)

    def encode(self) -> bytes:
        """Return the wire payload (JSON writes the int system ids as its string keys)."""
        return wire.dump(
            "clock_tick",
            SIMCONTROL_SCHEMA_VERSION,
            {"tick": self.tick, "t_next": self.t_next_s, "seqs": self.setpoint_seqs},
        )

    @classmethod
    def decode(cls, payload: bytes) -> ClockTick:
        """Parse a wire payload; raise ContractError if malformed."""
        obj = wire.load(payload, "clock_tick", SIMCONTROL_SCHEMA_VERSION)
        seqs = obj.get("seqs", {})
        if not isinstance(seqs, dict):
            raise ContractError(f"clock_tick.seqs = {seqs!r} is not a mapping")
        try:
            parsed = {int(k): int(v) for k, v in seqs.items()}
        except (TypeError, ValueError) as exc:
            raise ContractError(f"clock_tick.seqs = {seqs!r} is not id -> seq") from exc
        return cls(
            tick=wire.field(obj, "tick", "clock_tick", int),
            t_next_s=wire.field(obj, "t_next", "clock_tick", float),
            setpoint_seqs=parsed,
        )


@dataclass(frozen=True, slots=True)
class VehicleStart:
    """Where and how one vehicle starts an episode: landed and disarmed at pos_enu_m."""

    vehicle_id: int
    pos_enu_m: Vec3
    yaw_rad: float = 0.0
    battery_pct: float = 100.0


@dataclass(frozen=True, slots=True)
class SimReset:
    """Put the named vehicles back at an episode's start, sim time zero, without a restart."""

    episode: str
    starts: tuple[VehicleStart, ...]

    def encode(self) -> bytes:
        """Return the wire payload."""
        return wire.dump(
            "sim_reset",
            SIMCONTROL_SCHEMA_VERSION,
            {
                "episode": self.episode,
                "starts": [
                    {
                        "id": s.vehicle_id,
                        "pos": list(s.pos_enu_m),
                        "yaw": s.yaw_rad,
                        "bat": s.battery_pct,
                    }
                    for s in self.starts
                ],
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> SimReset:
        """Parse a wire payload; raise ContractError if malformed."""
        obj = wire.load(payload, "sim_reset", SIMCONTROL_SCHEMA_VERSION)
        raw = obj.get("starts")
        if not isinstance(raw, list):
            raise ContractError(f"sim_reset.starts = {raw!r} is not a list")
        starts = tuple(
            VehicleStart(
                vehicle_id=wire.field(s, "id", "sim_reset.starts", int),
                pos_enu_m=wire.vec3(s, "pos", "sim_reset.starts"),
                yaw_rad=wire.field(s, "yaw", "sim_reset.starts", float),
                battery_pct=wire.field(s, "bat", "sim_reset.starts", float),
            )
            for s in raw
            if isinstance(s, dict)
        )
        if len(starts) != len(raw):
            raise ContractError("sim_reset.starts holds an entry that is not a mapping")
        return cls(episode=wire.field(obj, "episode", "sim_reset", str), starts=starts)


@dataclass(frozen=True, slots=True)
class SimWind:
    """The steady wind, local ENU m/s, that every vehicle of the fleet flies in."""

    wind_enu_m_s: Vec3

    def encode(self) -> bytes:
        """Return the wire payload."""
        return wire.dump("sim_wind", SIMCONTROL_SCHEMA_VERSION, {"wind": list(self.wind_enu_m_s)})

    @classmethod
    def decode(cls, payload: bytes) -> SimWind:
        """Parse a wire payload; raise ContractError if malformed."""
        obj = wire.load(payload, "sim_wind", SIMCONTROL_SCHEMA_VERSION)
        return cls(wind_enu_m_s=wire.vec3(obj, "wind", "sim_wind"))
