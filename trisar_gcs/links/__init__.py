"""The ground station's wires: MAVLink links, the Zenoh fleet bus, the lockstep and realtime clocks.

`mavlink_link` is the only ground-side importer of pymavlink and `bus` the only one of zenoh;
`mavframe` and `bridge` are pure (frame headers, telemetry folding), `transport` holds sockets.
"""
