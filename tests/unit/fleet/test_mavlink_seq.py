"""The MAVLink header seq order the lockstep setpoint wait relies on (modulo 256)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from trisar_fleet.mavlink.codec import seq_at_or_after


def test_same_and_newer_hold_older_does_not() -> None:
    assert seq_at_or_after(141, 141)
    assert seq_at_or_after(142, 141)  # the wedge: holding a newer setpoint than the tick names
    assert not seq_at_or_after(140, 141)


def test_order_survives_the_wrap() -> None:
    assert seq_at_or_after(0, 255)
    assert seq_at_or_after(3, 250)
    assert not seq_at_or_after(255, 0)
    assert not seq_at_or_after(250, 3)


@given(st.integers(0, 255), st.integers(0, 127))
def test_up_to_127_messages_later_is_after_and_never_before(ref: int, ahead: int) -> None:
    later = (ref + ahead) % 256
    assert seq_at_or_after(later, ref)
    assert ahead == 0 or not seq_at_or_after(ref, later)
