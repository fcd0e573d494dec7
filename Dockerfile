# uvpilot daemon image: `docker build -t uvpilot .` then
#   docker run --rm --network host uvpilot --config usv-sitl --autopilot udpin:0.0.0.0:14550
# Configs and missions are the wheel's own, by name (usv-sitl, quad-sitl, examples/px4, ...);
# for your own, mount it and give its path: -v $PWD/my.yaml:/etc/uvpilot/my.yaml ... --config /etc/uvpilot/my.yaml
# Keep logs, state and the LMI cache across runs with -v uvpilot-data:/var/lib/uvpilot -v uvpilot-cache:/var/cache/uvpilot.
# Ports (UDP, as the config says): 14550 the autopilot link of the shipped configs, 14560 the ground stations';
# with --network host they are the host's. A serial flight controller: --device /dev/ttyAMA0 --group-add dialout.

# Build the wheel from the source; only the installed wheel goes into the image.
FROM python:3.11-slim AS wheel
WORKDIR /src
COPY pyproject.toml README.md ./
COPY uvpilot ./uvpilot
RUN pip wheel --no-cache-dir --no-deps -w /dist .

FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1
COPY --from=wheel /dist/ /tmp/dist/
RUN pip install --no-cache-dir /tmp/dist/uvpilot-*.whl && rm -rf /tmp/dist \
    && useradd --system --user-group --home-dir /var/lib/uvpilot --shell /usr/sbin/nologin uvpilot \
    && mkdir -p /var/lib/uvpilot /var/cache/uvpilot /var/log/uvpilot \
    && chown uvpilot:uvpilot /var/lib/uvpilot /var/cache/uvpilot /var/log/uvpilot
# As deploy/uvpilot.service lays it out: a config's relative log and state directories go under
# $XDG_STATE_HOME/uvpilot = /var/lib/uvpilot (usv-sitl: /var/lib/uvpilot/usv-sitl/{logs,state}), the LMI
# designs under $XDG_CACHE_HOME/uvpilot/synthesis = /var/cache/uvpilot/synthesis; all owned by uvpilot.
ENV HOME=/var/lib/uvpilot XDG_STATE_HOME=/var/lib XDG_CACHE_HOME=/var/cache
WORKDIR /var/lib/uvpilot
USER uvpilot
EXPOSE 14550/udp 14560/udp

# The daemon notifies as under systemd (uvpilot.service.sd_notify), with nobody listening between checks.
# Healthy when a watchdog kick comes within WATCHDOG_USEC: every vehicle's GNC loop has made a pass since
# the kick before (uvpilot.service.healthcheck binds the socket while it waits). start-period: the first
# kick needs the links open and, in lockstep, the SITL talking.
ENV NOTIFY_SOCKET=/tmp/uvpilot-notify.sock WATCHDOG_USEC=10000000
HEALTHCHECK --interval=30s --timeout=20s --start-period=60s --retries=3 \
    CMD ["python", "-m", "uvpilot.service.healthcheck"]

ENTRYPOINT ["uvpilot", "run"]
CMD ["--config", "usv-sitl"]
