# One image for every role: drone fleet, ground station, Zenoh router.
FROM python:3.11-slim
WORKDIR /opt/trisar
COPY pyproject.toml README.md ./
COPY trisar_fleet ./trisar_fleet
COPY trisar_gcs ./trisar_gcs
COPY fdm_models ./fdm_models
COPY mission_files ./mission_files
RUN pip install --no-cache-dir . && useradd --create-home trisar
USER trisar
WORKDIR /home/trisar
ENTRYPOINT ["trisar"]
CMD ["--help"]
