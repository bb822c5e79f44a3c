# One image for every role: drone fleet, ground station, Zenoh router.
FROM python:3.11-slim
WORKDIR /opt/trisar
COPY pyproject.toml README.md ./
COPY trisar_fleet ./trisar_fleet
COPY trisar_gcs ./trisar_gcs
COPY fdm_models ./fdm_models
COPY mission_files ./mission_files
# The control step's compiled loops (numba) are compiled here once, into a cache the user owns,
# so that no ground station compiles them at start-up.
ENV NUMBA_CACHE_DIR=/opt/trisar/numba-cache
RUN pip install --no-cache-dir . && useradd --create-home trisar \
    && python -c "from trisar_gcs.control.step import warm_up; \
from trisar_gcs.episode.loop import control_config; \
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario; \
warm_up(control_config(load_scenario(default_scenario_path())))" \
    && chown -R trisar /opt/trisar/numba-cache
USER trisar
WORKDIR /home/trisar
ENTRYPOINT ["trisar"]
CMD ["--help"]
