# seaskim two-process SITL in containers, all from the one image the Dockerfile builds.
#
#   docker-compose up --build        plant + autopilot in lockstep, one `gcs sim` flight
#                                    streamed live to the rerun web viewer at
#                                    http://localhost:9090
#   docker-compose run --rm gcs      another `gcs sim` flight (results in the `runs` volume)
#
# Services reach each other by service name on the compose network; inside a container
# 127.0.0.1 is that container alone, so every listening socket binds 0.0.0.0.
# Plant link: MAVLink 2 over UDP, plant 5760 <-> autopilot 5761 (docs/protocol.md).
# GCS link: autopilot 14555/udp (published for a ground station on the host).
# Choose the flight with SEA_STATE, SEED and CONTROLLER in the environment or in .env.

x-seaskim: &seaskim
  build: .
  image: seaskim:latest
  init: true
  environment:
    RERUN_ANALYTICS: "0"

services:
  plant:
    <<: *seaskim
    command:
      - sitl-plant
      - --bind
      - 0.0.0.0:5760
      - --autopilot
      - autopilot:5761
      - --sea-state
      - "${SEA_STATE:-7}"
      - --seed
      - "${SEED:-0}"
      - --link-timeout
      - "10"
    expose:
      - 5760/udp
    # Started after the autopilot, so the name `autopilot` resolves; the 10 s link timeout
    # covers the autopilot's start-up. One flight, then exit.
    depends_on:
      - autopilot
    restart: "no"

  autopilot:
    <<: *seaskim
    command:
      - autopilot
      - --bind
      - 0.0.0.0:5761
      - --gcs-bind
      - 0.0.0.0:14555
      - --controller
      - "${CONTROLLER:-ndoab}"
      - --paper-gains
      - "${SEA_STATE:-7}"
    expose:
      - 5761/udp
      - 14555/udp
    # A ground station on the host connects with udpout:127.0.0.1:14555 (MAVProxy
    # --master=udpout:127.0.0.1:14555). The autopilot answers the plant at the address its
    # datagrams come from, so it needs no plant address.
    ports:
      - 14555:14555/udp
    # Comes back if it exits on a failure (e.g. `plant` not resolvable yet at its start).
    restart: on-failure

  # `gcs sim` as it is today: one self-contained two-process flight (it starts its own
  # autopilot and sitl-plant inside this container, on loopback), then a summary in the
  # `runs` volume. Exit code 0 when the flight completed.
  gcs:
    <<: *seaskim
    command:
      - gcs
      - sim
      - --sea-state
      - "${SEA_STATE:-7}"
      - --seed
      - "${SEED:-0}"
      - --controller
      - "${CONTROLLER:-ndoab}"
      - --out
      - /home/seaskim/runs/sim
      - --rerun
      - connect
      - rerun+http://rerun:9876/proxy
    volumes:
      - runs:/home/seaskim/runs
    # Streams the flight live to the `rerun` service's web viewer (and writes flight.rrd).
    depends_on:
      - rerun
    restart: "no"

  rerun:
    <<: *seaskim
    command:
      - rerun
      - --serve-web
      - --bind
      - 0.0.0.0
      - --web-viewer-port
      - "9090"
      - --port
      - "9876"
    expose:
      - "9090"
      - "9876"
    ports:
      - 9090:9090
      - 9876:9876
    restart: unless-stopped

volumes:
  runs:
