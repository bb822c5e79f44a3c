# A fleet, a ground station and a Zenoh router in three containers, flying in realtime.
# Build and start from the repository root:  docker compose -f docker/compose.yaml up --build
# The drones send MAVLink to the gcs container (ArduCopter ports 14550 + 10 i); every process
# joins the router with an explicit tcp endpoint (multicast scouting is off everywhere).
services:
  router:
    build: { context: .., dockerfile: docker/Dockerfile }
    command: ["zenoh-router", "--listen", "tcp/0.0.0.0:7447"]

  fleet:
    build: { context: .., dockerfile: docker/Dockerfile }
    depends_on: [router]
    command: ["fleet", "up", "--count", "5", "--fleet", "compose", "--clock", "realtime",
              "--mavlink-host", "gcs", "--zenoh-connect", "tcp/router:7447"]

  gcs:
    build: { context: .., dockerfile: docker/Dockerfile }
    depends_on: [router, fleet]
    command: ["gcs", "--fleet", "compose", "--clock", "realtime",
              "--zenoh-connect", "tcp/router:7447",
              "--mavlink", "udpin:0.0.0.0:14550", "--mavlink", "udpin:0.0.0.0:14560",
              "--mavlink", "udpin:0.0.0.0:14570", "--mavlink", "udpin:0.0.0.0:14580",
              "--mavlink", "udpin:0.0.0.0:14590", "--out", "/home/trisar/runs/compose"]
    volumes: ["./runs:/home/trisar/runs"]
