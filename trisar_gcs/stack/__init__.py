"""The fleet seam over MAVLink + Zenoh and the processes behind it.

`stack.FleetStack` runs drone processes (or attaches to running vehicles) with a Zenoh session,
a fleet view, one MAVLink link per vehicle and a clock; `fleet.MavlinkFleet` is the episode
loop's `Fleet` over them; `bringup` is the take-off phase per flight stack.
"""
