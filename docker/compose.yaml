# ambd in simulation with a persistent SQLite volume.
#   docker compose -f docker/compose.yaml up --build
# The first start prints an operator token (also in the volume, /data/.operator-token).
services:
  ambd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      args:
        BASE: debian:bookworm
    image: localhost/amb-sim
    ports:
      - "8080:8080"
    volumes:
      - amb-data:/data
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/api/v1/health"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s
    # Real-time scheduling of the 10 kHz loop on a real host (ambd reports the
    # policy it obtained in GET /api/v1/rig; without these it runs SCHED_OTHER):
    cap_add:
      - SYS_NICE
    ulimits:
      rtprio: 99
      memlock: -1
    stop_signal: SIGTERM
    stop_grace_period: 15s
volumes:
  amb-data:
