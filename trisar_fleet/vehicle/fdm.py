"""The JSBSim adapter: loads the project's quadcopter and moves numbers in and out of it.

The only module of the project that imports `jsbsim`. It owns one `FGFDMExec`, places the vehicle
on the ground at a local ENU spawn point, steps the physics, and reads the vehicle's state in local
ENU (SI units) through cached property nodes, the cheapest access path from Python (about 0.1 us
a read, against 0.2 us for `fdm[name]` and 0.5 us for `get_property_value`). The inner loops
(attitude, rate, mixer, motor lag) run inside the model's flight-control system in C++.
"""

from __future__ import annotations

import math
from operator import call

import jsbsim

import fdm_models
from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.frames import (
    GeodeticOrigin,
    enu_to_geodetic,
    geodetic_to_enu,
    yaw_enu_to_ned,
)
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ, PHYSICS_HZ_MAX, PHYSICS_HZ_MIN
from trisar_fleet.vehicle.errors import FdmError
from trisar_fleet.vehicle.types import FdmSample, Vec3

MODEL_NAME = "trisar_quad"
FT_M = 0.3048
# The FDM flies about a fixed geodetic point; local ENU is the tangent plane there.
FDM_ORIGIN = GeodeticOrigin(lat_deg=0.0, lon_deg=0.0, alt_m=0.0)
# Height of the CG above the terrain when the feet rest on it (0.12 m legs, spring sag).
REST_HEIGHT_M = 0.116
DEG = math.pi / 180.0
# An IC position no start uses (lat, lon deg, terrain ft), written before every start's own.
_IC_SENTINEL = (-0.0123456789, 0.0234567891, 1234.5)


_CLOCK = "simulation/sim-time-sec"
_READ = (
    "position/lat-geod-deg",
    "position/long-gc-deg",
    "position/h-sl-meters",
    "velocities/v-east-fps",
    "velocities/v-north-fps",
    "velocities/v-down-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
    "position/h-agl-ft",
)
_WRITE = (
    "fcs/roll-cmd-rad",
    "fcs/pitch-cmd-rad",
    "fcs/yaw-rate-cmd-rad_sec",
    "fcs/thrust-cmd-n",
    "fcs/armed",
)
_MOTORS = tuple(f"fcs/motor{i}-thrust-n" for i in range(1, 5))  # ArduCopter's motor order
_WIND = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
_GAINS = ("fcs/gain/att-kp", "fcs/gain/rate-rp-kp", "fcs/gain/rate-y-kp")


class QuadFdm(Closing):
    """One JSBSim quadcopter; a context manager, `close()` releases the FDM."""

    def __init__(self, physics_hz: float = DEFAULT_PHYSICS_HZ, model: str = MODEL_NAME) -> None:
        if not (math.isfinite(physics_hz) and PHYSICS_HZ_MIN <= physics_hz <= PHYSICS_HZ_MAX):
            raise ValueError(
                f"physics_hz = {physics_hz} is outside [{PHYSICS_HZ_MIN:g}, {PHYSICS_HZ_MAX:g}]"
            )
        jsbsim.FGJSBBase().debug_lvl = 0  # silences the banner printed by the constructor
        root = fdm_models.root_dir()
        self._fdm = jsbsim.FGFDMExec(str(root), None)
        self._fdm.set_debug_level(0)
        if not self._fdm.load_model(model):
            raise FdmError(f"{root}/aircraft/{model}/{model}.xml: JSBSim could not load it")
        self.dt_s = 1.0 / physics_hz
        self._fdm.set_dt(self.dt_s)
        pm = self._fdm.get_property_manager()
        self._clock = self._node(pm, _CLOCK).get_double_value
        self._get = [self._node(pm, n).get_double_value for n in _READ]
        self._set = [self._node(pm, n).set_double_value for n in _WRITE]
        self._wind = [self._node(pm, n).set_double_value for n in _WIND]
        self._motors = [self._node(pm, n).get_double_value for n in _MOTORS]
        self._wind_enu_m_s: Vec3 = (0.0, 0.0, 0.0)
        self._gains = [self._node(pm, n).set_double_value for n in _GAINS]
        self._run = self._fdm.run
        self.mass_kg = self._fdm["inertia/weight-lbs"] * 0.45359237
        self.motor_max_n = self._fdm["fcs/gain/motor-max-n"]
        self.reset((0.0, 0.0, 0.0), 0.0)

    @staticmethod
    def _node(pm: jsbsim.FGPropertyManager, name: str) -> jsbsim.FGPropertyNode:
        node = pm.get_node(name)
        if node is None:
            raise FdmError(f"JSBSim model {MODEL_NAME} has no property {name}")
        return node

    def reset(self, start_enu_m: Vec3, yaw_enu_rad: float) -> None:
        """Place the vehicle at rest on level ground whose height is start_enu_m[2].

        Reported heights are of the feet: z = start_enu_m[2] and height_agl_m = 0 at rest.
        """
        lat, lon, alt = enu_to_geodetic(start_enu_m, FDM_ORIGIN)
        fdm = self._fdm
        # JSBSim's IC setters convert from the IC they overwrite, so the last bits of the start
        # depended on the previous reset (same latitude again: another rounding): a reset fleet
        # drifted apart from a fresh one. Overwriting a fixed IC first makes every start the same.
        self._write_position_ic(*_IC_SENTINEL)
        self._write_position_ic(lat, lon, alt / FT_M)
        for name in (
            "ic/u-fps",
            "ic/v-fps",
            "ic/w-fps",
            "ic/p-rad_sec",
            "ic/q-rad_sec",
            "ic/r-rad_sec",
            "ic/phi-deg",
            "ic/theta-deg",
        ):
            fdm[name] = 0.0
        fdm["ic/psi-true-deg"] = math.degrees(yaw_enu_to_ned(yaw_enu_rad)) % 360.0
        self.command(0.0, 0.0, 0.0, 0.0, armed=False)
        # ResetToInitialConditions re-inits every model (FCS filters and integrators, engines,
        # ground reactions) and then runs the IC, so a reset flies exactly like a fresh boot.
        fdm.reset_to_initial_conditions(0)
        if not fdm.run_ic():
            raise FdmError(f"JSBSim model {MODEL_NAME}: initial conditions rejected")
        self.set_wind(self._wind_enu_m_s)  # the re-init zeroed the atmosphere's wind

    def _write_position_ic(self, lat_deg: float, lon_deg: float, terrain_ft: float) -> None:
        fdm = self._fdm
        fdm["ic/lat-geod-deg"] = lat_deg
        fdm["ic/long-gc-deg"] = lon_deg
        fdm["ic/terrain-elevation-ft"] = terrain_ft
        fdm["ic/h-agl-ft"] = REST_HEIGHT_M / FT_M

    def step(self, n: int) -> None:
        """Advance the physics by n steps of dt_s."""
        run = self._run
        for _ in range(n):
            run()

    def command(
        self, roll_rad: float, pitch_rad: float, yaw_rate_rad_s: float, thrust_n: float, armed: bool
    ) -> None:
        """Write the inner loops' setpoints (NED Euler roll/pitch, body yaw rate, thrust N)."""
        s = self._set
        s[0](roll_rad)
        s[1](pitch_rad)
        s[2](yaw_rate_rad_s)
        s[3](thrust_n)
        s[4](1.0 if armed else 0.0)

    def set_wind(self, wind_enu_m_s: Vec3) -> None:
        """Set the steady wind (air velocity, local ENU m/s); it survives resets."""
        self._wind_enu_m_s = wind_enu_m_s
        e, n, u = wind_enu_m_s
        self._wind[0](n / FT_M)
        self._wind[1](e / FT_M)
        self._wind[2](-u / FT_M)

    def set_gains(self, att_p: float, rate_rp_p: float, rate_y_p: float) -> None:
        """Override the flight-control system's inner-loop gains."""
        self._gains[0](att_p)
        self._gains[1](rate_rp_p)
        self._gains[2](rate_y_p)

    def sample(self, sim_time_s: float | None = None) -> FdmSample:
        """Read the current truth in local ENU and SI units.

        sim_time_s, when given, stamps the sample instead of JSBSim's own clock, which
        accumulates rounding over long runs.
        """
        lat, lon, h, ve, vn, vd, phi, theta, psi, p, q, r, agl = map(call, self._get)
        e, n, u = geodetic_to_enu(lat, lon, h, FDM_ORIGIN)
        fields = (  # in field order (as VehicleState, built with tuple.__new__)
            self._clock() if sim_time_s is None else sim_time_s,
            (e, n, u - REST_HEIGHT_M),
            (ve * FT_M, vn * FT_M, -vd * FT_M),
            (phi, theta, psi),
            (p, q, r),
            agl * FT_M - REST_HEIGHT_M,
        )
        return tuple.__new__(FdmSample, fields)

    def motor_thrusts_n(self) -> tuple[float, ...]:
        """Return each motor's thrust now, newtons, in ArduCopter's motor order."""
        return tuple(g() for g in self._motors)

    def close(self) -> None:
        """Release the FDM; the object is unusable afterwards."""
        self._get = []
        self._set = []
        self._fdm = None  # type: ignore[assignment]
