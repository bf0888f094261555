# The fleet in containers, access-controlled: a zenohd router that admits only logged-in services
# (deploy/zenoh-acl/zenohd-secure.json5), the sim, server, evaluator, dashboard and scalable robots.
#   octofleet deploy credentials --robots 3 --out deploy/secrets
#   docker-compose --env-file deploy/secrets/.env up --build --scale robot=3
# Every service logs in with its own user; robot rK may publish only under its own keys. Scaled robots are
# named r1, r2, ... after their replica number (--name-from-replica), the names the credentials know, so
# --scale robot=N needs N <= --robots. Without the credentials this file does not start (the variables are
# required). docker-compose.open.yml is the open router, for a demo on a laptop.
# Robots on other machines log in as one of the robots the credentials name and no replica uses:
#   OCTOFLEET_ZENOH_PASSWORD=<its line in robots.env> octofleet robot --name r4 --zenoh-user r4 \
#     --fleet demo --mode client --connect tcp/<this-host>:7447
# Settings: OCTOFLEET_FLEET, OCTOFLEET_WORLD, OCTOFLEET_RTF, OCTOFLEET_TOKEN (dashboard writes).

x-octofleet: &octofleet
  image: octofleet:latest
  build:
    context: .
    dockerfile: deploy/Dockerfile
  restart: unless-stopped
  depends_on:
    router:
      condition: service_started
  stop_signal: SIGTERM
  stop_grace_period: 15s

services:
  router:
    image: eclipse/zenoh:1.10.2
    command: ["-c", "/etc/zenoh/zenohd.json5"]
    volumes:
      - "${OCTOFLEET_SECRETS:?run octofleet deploy credentials and docker-compose --env-file DIR/.env}/zenohd-secure.json5:/etc/zenoh/zenohd.json5:ro"
      - "${OCTOFLEET_SECRETS:?run octofleet deploy credentials}/zenoh-users.txt:/etc/octofleet/zenoh-users.txt:ro"
    ports:
      - "7447:7447"
    restart: unless-stopped

  sim:
    <<: *octofleet
    command: ["octofleet", "sim", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--rtf", "${OCTOFLEET_RTF:-1}", "--mode", "client", "--connect", "tcp/router:7447",
              "--zenoh-user", "sim"]
    environment:
      OCTOFLEET_ZENOH_PASSWORD: "${OCTOFLEET_SIM_PASSWORD:?run octofleet deploy credentials}"
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "sim", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "sim"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  server:
    <<: *octofleet
    command: ["octofleet", "server", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "server"]
    environment:
      OCTOFLEET_ZENOH_PASSWORD: "${OCTOFLEET_SERVER_PASSWORD:?run octofleet deploy credentials}"
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "server", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "server"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  evaluator:
    <<: *octofleet
    command: ["octofleet", "evaluator", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "evaluator"]
    environment:
      OCTOFLEET_ZENOH_PASSWORD: "${OCTOFLEET_EVALUATOR_PASSWORD:?run octofleet deploy credentials}"
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "evaluator", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "evaluator"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 120s

  dashboard:
    <<: *octofleet
    command: ["octofleet", "dashboard", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--connect", "tcp/router:7447",
              "--host", "0.0.0.0", "--dashboard-port", "8000", "--zenoh-user", "dashboard"]
    environment:
      OCTOFLEET_TOKEN: "${OCTOFLEET_TOKEN:-}"
      OCTOFLEET_ZENOH_PASSWORD: "${OCTOFLEET_DASHBOARD_PASSWORD:?run octofleet deploy credentials}"
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "dashboard", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "dashboard"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  # Scalable: replica N names itself rN (its Compose container name ends in _N; services/replica.py) and
  # logs in as rN with OCTOFLEET_ZENOH_PASSWORD_RN from robots.env.
  robot:
    <<: *octofleet
    command: ["octofleet", "robot", "--name-from-replica", "--fleet", "${OCTOFLEET_FLEET:-demo}",
              "--mode", "client", "--connect", "tcp/router:7447", "--zenoh-user", "{name}",
              "--join-timeout-s", "300"]
    env_file:
      - "${OCTOFLEET_SECRETS:?run octofleet deploy credentials}/robots.env"
    depends_on:
      sim:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "robot", "--name-from-replica",
             "--fleet", "${OCTOFLEET_FLEET:-demo}", "--mode", "client", "--connect", "tcp/router:7447",
             "--zenoh-user", "{name}"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 60s
