# The server and one end-to-end evaluation through it (DESIGN §8):
#
#   docker compose -f docker/compose.yaml up --build --exit-code-from eval
#
# The evaluation's files stay in the named volume `results` (summary.json, table.md, episodes/).
# Both containers run with a read-only root; neither writes outside /results (and /tmp).
name: slv

services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: server
    image: slv-server
    ports: ["8080:8080"]
    environment:
      SLV_DRAIN_SECONDS: "5"
      # One replica needs no shared key; with several, give them all the same secret.
      SLV_STATE_KEY: ${SLV_STATE_KEY:-}
    read_only: true
    tmpfs: [/tmp]
    # The image's HEALTHCHECK asks for liveness, which holds while the model is still loading;
    # the eval job checks /v2/health/ready once and gives up, so healthy here means ready.
    healthcheck:
      test: ["CMD", "/opt/slv/bin/slv-server", "--healthcheck", "--ready"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 30s
    # SIGTERM, then the drain: SLV_DRAIN_SECONDS (5) of refusing new sessions, then the listener
    # closes and listen() returns once requests in flight are answered and idle keep-alive
    # connections time out (10 s). A request is bounded by the read and write timeouts (5 + 5 s)
    # and its model call: at most 100 ER iterations over all its runs, 1.2 s with a 500-byte
    # instruction on a 2-vCPU VM, behind at most 16 queued calls, 19 s. 5 + 10 + 10 + 19 s < 50 s;
    # Compose's default is only 10 s.
    stop_grace_period: 50s
    restart: unless-stopped

  eval:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: sim
    image: slv-sim
    depends_on:
      server:
        condition: service_healthy
    # After the image's entrypoint (slv-sim --scene ...): Table II, one episode per task and
    # case, each without and with the error regression.
    command: [eval, --server, "http://server:8080", --out, /results, --episodes, "1"]
    volumes: ["results:/results"]
    read_only: true
    tmpfs: [/tmp]
    restart: "no"

volumes:
  results:
