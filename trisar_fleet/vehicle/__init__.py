"""One simulated quadcopter: JSBSim physics and the onboard autopilot, stepped in sim time.

Knows nothing of sockets; the MAVLink endpoint and the Zenoh publisher are adapters around it.
"""
