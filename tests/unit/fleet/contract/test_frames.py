"""Frames: ENU <-> NED and ENU <-> WGS-84, both ways, against known points."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle

import pytest
from hypothesis import given
from hypothesis import strategies as st

from trisar_fleet.contract.frames import (
    WGS84_A_M,
    WGS84_E2,
    GeodeticOrigin,
    enu_to_geodetic,
    enu_to_ned,
    geodetic_to_enu,
    ned_to_enu,
    wrap_pi,
    yaw_enu_to_ned,
    yaw_ned_to_enu,
)

metres = st.floats(-5000.0, 5000.0, allow_nan=False)
origins = st.builds(
    GeodeticOrigin,
    lat_deg=st.floats(-80.0, 80.0),
    lon_deg=st.floats(-180.0, 180.0),
    alt_m=st.floats(-100.0, 4000.0),
)


@given(st.tuples(metres, metres, metres))
def test_enu_ned_round_trip(v: tuple[float, float, float]) -> None:
    assert ned_to_enu(enu_to_ned(v)) == v
    assert enu_to_ned(ned_to_enu(v)) == v


def test_enu_to_ned_axes() -> None:
    # East 1, north 2, up 3 is north 2, east 1, down -3.
    assert enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)


@given(st.tuples(metres, metres, metres), origins)
def test_geodetic_round_trip(pos: tuple[float, float, float], origin: GeodeticOrigin) -> None:
    lat, lon, alt = enu_to_geodetic(pos, origin)
    back = geodetic_to_enu(lat, lon, alt, origin)
    for a, b in zip(back, pos, strict=True):
        assert a == pytest.approx(b, abs=1e-6)


@given(origins, st.floats(-0.01, 0.01), st.floats(-0.01, 0.01))
def test_geodetic_to_enu_round_trip(origin: GeodeticOrigin, dlat: float, dlon: float) -> None:
    lat, lon = origin.lat_deg + dlat, origin.lon_deg + dlon
    east, north, up = geodetic_to_enu(lat, lon, origin.alt_m + 5.0, origin)
    lat2, lon2, alt2 = enu_to_geodetic((east, north, up), origin)
    assert lat2 == pytest.approx(lat, abs=1e-10)
    assert (lon2 - lon + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-10)
    assert alt2 == pytest.approx(origin.alt_m + 5.0)


def test_one_arc_minute_north_is_about_a_nautical_mile() -> None:
    origin = GeodeticOrigin(45.0, 7.0, 0.0)
    east, north, _ = geodetic_to_enu(45.0 + 1.0 / 60.0, 7.0, 0.0, origin)
    assert east == pytest.approx(0.0, abs=1e-9)
    # WGS-84 meridian arc of one minute at 45 deg latitude is 1852.2 m.
    assert north == pytest.approx(1852.2, abs=0.5)


def test_east_metre_shrinks_with_latitude() -> None:
    equator = enu_to_geodetic((1000.0, 0.0, 0.0), GeodeticOrigin(0.0, 0.0, 0.0))[1]
    sixty = enu_to_geodetic((1000.0, 0.0, 0.0), GeodeticOrigin(60.0, 0.0, 0.0))[1]
    # 1/cos(60) = 2, less the 0.25 % by which the prime-vertical radius grows with latitude.
    assert sixty == pytest.approx(2.0 * equator / 1.0025, rel=2e-4)


@given(st.floats(-10.0, 10.0))
def test_yaw_round_trip(yaw: float) -> None:
    back = yaw_ned_to_enu(yaw_enu_to_ned(yaw))
    assert abs(wrap_pi(back - yaw)) < 1e-9


def test_yaw_facing_north() -> None:
    # Facing north is 90 deg in ENU and 0 in NED; facing east is 0 in ENU and 90 in NED.
    assert yaw_enu_to_ned(math.pi / 2) == pytest.approx(0.0)
    assert yaw_enu_to_ned(0.0) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    ("lat", "lon", "alt"), [(90.0, 0.0, 0.0), (0.0, 181.0, 0.0), (0.0, 0.0, math.nan)]
)
def test_bad_origin_is_refused(lat: float, lon: float, alt: float) -> None:
    with pytest.raises(ValueError, match="origin"):
        GeodeticOrigin(lat, lon, alt)


def _radii(lat_deg: float) -> tuple[float, float, float]:
    """The tangent plane as the conversions computed it before the origin kept it."""
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - WGS84_E2 * s * s)
    return WGS84_A_M * (1.0 - WGS84_E2) / (w**3), WGS84_A_M / w, math.cos(math.radians(lat_deg))


@given(origins, metres, metres, st.floats(-1e-2, 1e-2), st.floats(-1e-2, 1e-2))
def test_conversions_are_the_radians_formulas_bit_for_bit(
    origin: GeodeticOrigin, east: float, north: float, dlat: float, dlon: float
) -> None:
    r_meridian, r_normal, cos_lat = _radii(origin.lat_deg)
    lat, lon = origin.lat_deg + dlat, origin.lon_deg + dlon
    wrapped = (lon - origin.lon_deg + 180.0) % 360.0 - 180.0
    assert geodetic_to_enu(lat, lon, 10.0, origin) == (
        math.radians(wrapped) * r_normal * cos_lat,
        math.radians(lat - origin.lat_deg) * r_meridian,
        10.0 - origin.alt_m,
    )
    assert enu_to_geodetic((east, north, 1.0), origin) == (
        origin.lat_deg + math.degrees(north / r_meridian),
        origin.lon_deg + math.degrees(east / (r_normal * cos_lat)),
        origin.alt_m + 1.0,
    )


def test_an_origin_keeps_its_plane_through_copies_and_replace() -> None:
    origin = GeodeticOrigin(-35.363261, 149.165230, 584.0)
    point = (45.0, 30.0, 2.0)
    twins = [copy.deepcopy(origin), pickle.loads(pickle.dumps(origin))]
    assert all(enu_to_geodetic(point, t) == enu_to_geodetic(point, origin) for t in twins)
    moved = dataclasses.replace(origin, lat_deg=47.0)
    assert enu_to_geodetic(point, moved) == enu_to_geodetic(
        point, GeodeticOrigin(47.0, 149.165230, 584.0)
    )
    assert [f.name for f in dataclasses.fields(origin)] == ["lat_deg", "lon_deg", "alt_m"]
    assert repr(origin) == "GeodeticOrigin(lat_deg=-35.363261, lon_deg=149.16523, alt_m=584.0)"
