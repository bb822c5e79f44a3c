"""MAVLink side of the vehicle: the endpoint that makes a Vehicle look like ArduCopter or PX4."""
