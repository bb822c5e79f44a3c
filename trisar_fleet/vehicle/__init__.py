"""One simulated quadcopter: JSBSim physics and the onboard autopilot, stepped in sim time.

Knows nothing of sockets; the MAVLink endpoint and the Zenoh publisher are adapters around it.
`vehicle.Vehicle` is the facade. Pure cores (no jsbsim, no clock): `types`, `params`, `control`,
`autopilot`, `commands`, `failsafe`, `battery`, `errors`. The one adapter: `fdm` (jsbsim).
Importing this package imports nothing else, so cores stay light.
"""
