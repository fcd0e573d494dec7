# uvpilot daemon image: `docker build -t uvpilot .` then
#   docker run --rm --network host uvpilot --config usv-sitl --autopilot udpin:0.0.0.0:14550
# Configs and missions are the wheel's own, by name (usv-sitl, quad-sitl, examples/px4, ...);
# for your own, mount it and give its path: -v $PWD/my.yaml:/etc/uvpilot/my.yaml ... --config /etc/uvpilot/my.yaml
# Keep logs, state and the LMI cache across runs with -v uvpilot-data:/var/lib/uvpilot -v uvpilot-cache:/var/cache/uvpilot.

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
    && mkdir -p /var/lib/uvpilot /var/cache/uvpilot \
    && chown uvpilot:uvpilot /var/lib/uvpilot /var/cache/uvpilot
# The shipped configs write logs/ and state/ relative to the working directory: /var/lib/uvpilot.
# LMI designs are cached in $XDG_CACHE_HOME/uvpilot/synthesis.
ENV HOME=/var/lib/uvpilot XDG_STATE_HOME=/var/lib/uvpilot XDG_CACHE_HOME=/var/cache/uvpilot
WORKDIR /var/lib/uvpilot
USER uvpilot

ENTRYPOINT ["uvpilot", "run"]
CMD ["--config", "usv-sitl"]
