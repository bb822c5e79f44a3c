"""The FDM's sample places JSBSim's geodetic position in local ENU as contract.frames does.

QuadFdm.sample reads its properties through cached nodes in a fixed order; the position must
be geodetic_to_enu of the latitude, longitude and height JSBSim reports, to the last bit.
"""

from __future__ import annotations

import pytest

from trisar_fleet.contract.frames import geodetic_to_enu
from trisar_fleet.vehicle.fdm import FDM_ORIGIN, REST_HEIGHT_M, QuadFdm

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

STARTS = ((0.0, 0.0, 0.0), (1234.5, -987.25, 3.0), (-4.0e4, 2.5e4, -12.0), (-1e-9, 1e-9, 0.5))


@pytest.mark.parametrize("start", STARTS)
def test_sample_position_is_geodetic_to_enu_bit_for_bit(start: tuple[float, float, float]) -> None:
    with QuadFdm() as fdm:
        fdm.reset(start, 0.3)
        fdm.command(0.05, -0.05, 0.1, 2.0 * fdm.mass_kg * 9.81, armed=True)
        for _ in range(20):
            fdm.step(4)
            raw = fdm._fdm
            lat, lon = raw["position/lat-geod-deg"], raw["position/long-gc-deg"]
            e, n, u = geodetic_to_enu(lat, lon, raw["position/h-sl-meters"], FDM_ORIGIN)
            assert fdm.sample(1.0).pos_enu_m == (e, n, u - REST_HEIGHT_M)


def test_sample_is_stamped_with_jsbsim_time_unless_given_one() -> None:
    with QuadFdm() as fdm:
        fdm.step(10)
        assert fdm.sample().sim_time_s == fdm._fdm["simulation/sim-time-sec"]
        assert fdm.sample(7.0).sim_time_s == 7.0
