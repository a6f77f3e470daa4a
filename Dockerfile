# One image for every seaskim process: sitl-plant, autopilot, gcs and the rerun viewer
# (docker-compose.yml runs each as a service). Every dependency installs from a binary wheel,
# so the slim image needs no compiler.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_ROOT_USER_ACTION=ignore \
    RERUN_ANALYTICS=0 \
    NUMBA_CACHE_DIR=/opt/seaskim/numba-cache

# Only what the package needs (pyproject.toml names README.md as its readme).
WORKDIR /src
COPY pyproject.toml README.md ./
COPY seaskim ./seaskim
COPY sitl_plant ./sitl_plant
COPY autopilot ./autopilot
COPY gcs_tools ./gcs_tools
RUN pip install . \
    && python -c "import seaskim, sitl_plant, autopilot, gcs_tools, pymavlink, rerun" \
    && cd / && rm -rf /src

RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin seaskim
# numba's compile cache, filled at build time (`gcs warm`: what the autopilot, the plant and
# the in-process runner compile), so no container compiles at start-up; owned by the user so
# a specialisation the warm-up did not meet can still be added.
RUN mkdir -p "$NUMBA_CACHE_DIR" \
    && gcs warm \
    && chown -R seaskim "$NUMBA_CACHE_DIR"
USER seaskim
WORKDIR /home/seaskim
# runs/ exists in the image so a named volume mounted there is owned by this user.
RUN mkdir runs
# The viewer reads its analytics choice from the user's config, not from RERUN_ANALYTICS.
RUN rerun analytics disable >/dev/null

# plant link (plant, autopilot), GCS link, rerun web viewer (HTTP) and gRPC proxy.
EXPOSE 5760/udp 5761/udp 14550/udp 9090/tcp 9876/tcp
CMD ["gcs", "--help"]
