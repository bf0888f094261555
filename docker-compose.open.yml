# The OPEN fleet, for a demo on a laptop: a zenohd router WITHOUT logins or access rules (deploy/zenohd.json5).
# Anyone who reaches port 7447 can publish goals and boundaries. docker-compose.yml is the secure default.
#   docker-compose -f docker-compose.open.yml up --build --scale robot=3
# Robots on other machines join with:
#   octofleet robot --name r9 --fleet demo --mode client --connect tcp/<this-host>:7447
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
      - ./deploy/zenohd.json5:/etc/zenoh/zenohd.json5:ro
    ports:
      - "7447:7447"
    restart: unless-stopped

  sim:
    <<: *octofleet
    command: ["octofleet", "sim", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--rtf", "${OCTOFLEET_RTF:-1}", "--mode", "client", "--connect", "tcp/router:7447"]
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "sim", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  server:
    <<: *octofleet
    command: ["octofleet", "server", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--mode", "client", "--connect", "tcp/router:7447"]
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "server", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  evaluator:
    <<: *octofleet
    command: ["octofleet", "evaluator", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--world", "${OCTOFLEET_WORLD:-thesis-multi}",
              "--mode", "client", "--connect", "tcp/router:7447"]
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "evaluator", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 120s

  dashboard:
    <<: *octofleet
    command: ["octofleet", "dashboard", "--fleet", "${OCTOFLEET_FLEET:-demo}", "--connect", "tcp/router:7447",
              "--host", "0.0.0.0", "--dashboard-port", "8000"]
    environment:
      OCTOFLEET_TOKEN: "${OCTOFLEET_TOKEN:-}"
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "dashboard", "--fleet", "${OCTOFLEET_FLEET:-demo}",
             "--mode", "client", "--connect", "tcp/router:7447"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  # Scalable: each replica names itself after its container's host name.
  robot:
    <<: *octofleet
    command: ["octofleet", "robot", "--name-from-hostname", "--fleet", "${OCTOFLEET_FLEET:-demo}",
              "--mode", "client", "--connect", "tcp/router:7447", "--join-timeout-s", "300"]
    depends_on:
      sim:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "octofleet", "health", "--service", "robot", "--name-from-hostname",
             "--fleet", "${OCTOFLEET_FLEET:-demo}", "--mode", "client", "--connect", "tcp/router:7447"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 60s
