# One image for every OctoFleet service: sim, server, evaluator, robot, dashboard (the command picks one).
# Build from the repository root: docker build -f deploy/Dockerfile -t octofleet .
FROM python:3.11-slim

RUN apt-get update \
    && apt-get install -y --no-install-recommends libgl1 libegl1 libusb-1.0-0 libgomp1 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/octofleet
COPY pyproject.toml README.m[d] ./
COPY shared ./shared
COPY sim ./sim
COPY services ./services
RUN pip install --no-cache-dir . && useradd --create-home octofleet

USER octofleet
WORKDIR /home/octofleet
ENV PYTHONUNBUFFERED=1
CMD ["octofleet", "--help"]
