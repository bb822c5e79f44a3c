"""After a sim reset the message builder starts like a fresh one (a reset is a fresh boot)."""

from __future__ import annotations

import math

from tests.unit.fleet.test_mavlink_messages import _builder, _state
from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.messages import NO_TARGET_NED


def test_restart_forgets_settling_and_the_flown_target() -> None:
    fresh, b = _builder(Personality.ARDUCOPTER), _builder(Personality.ARDUCOPTER)
    b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=True))
    b.target_ned = ((1.0, 2.0, -0.5), 0.3)
    b.restart()
    booting = _state(armed=False, ready_to_arm=False)
    assert not b.settled and b.target_ned == NO_TARGET_NED
    for msg_id in (ids.SYS_STATUS, ids.GPS_RAW_INT, ids.POSITION_TARGET_LOCAL_NED):
        got, want = b.build(msg_id, booting).to_dict(), fresh.build(msg_id, booting).to_dict()
        assert got.keys() == want.keys()
        for key, value in want.items():
            same = value == got[key] or (
                isinstance(value, float) and math.isnan(value) and math.isnan(got[key])
            )
            assert same, (msg_id, key, got[key], value)
