# uvpilot daemon image: `docker build -t uvpilot .` then
#   docker run --rm --network host uvpilot --config config/usv-sitl.yaml --autopilot udpin:0.0.0.0:14550
# The package is installed in place (editable) so config/ and missions/ beside it are found.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1
WORKDIR /opt/uvpilot
COPY pyproject.toml README.md ./
COPY uvpilot ./uvpilot
COPY config ./config
COPY missions ./missions
RUN pip install --no-cache-dir -e . && useradd --system --home /opt/uvpilot uvpilot && mkdir -p logs state \
    && chown uvpilot logs state
USER uvpilot

ENTRYPOINT ["uvpilot", "run"]
CMD ["--config", "config/usv-sitl.yaml"]
