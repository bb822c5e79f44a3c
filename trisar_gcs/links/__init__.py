"""The ground station's wires: MAVLink links, the Zenoh fleet bus, the lockstep and realtime clocks.

`mavlink_link` and `mission_transfer` are the only ground-side importers of pymavlink and `bus`
the only one of zenoh; `navigator` drives goto and missions through them; `mavframe` and `bridge`
are pure (frame headers, telemetry folding), `transport` holds sockets.
"""
