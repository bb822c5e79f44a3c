"""One episode: the fleet seam, the loop, the variants, the blackboard, metrics and the record.

`loop.run_episode` is the only episode loop; every backend (the kinematic point-mass fleet here,
the MAVLink/Zenoh fleet of JSBSim drone processes) implements `fleet.Fleet`.
"""
