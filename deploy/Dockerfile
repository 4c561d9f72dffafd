# One image for every service; deploy/compose.py writes the compose file that runs one container
# per service.
# Untested on the development machine (no Docker engine there); see README.
FROM debian:12
WORKDIR /opt/blfnav
COPY . .
RUN ./deploy/setup.sh && ./deploy/build.sh && rm -rf /var/lib/apt/lists/*
ENV FASTRTPS_DEFAULT_PROFILES_FILE=/opt/blfnav/deploy/dds/fastdds_loopback.xml \
    SKIP_DEFAULT_XML_FILE=1 \
    CYCLONEDDS_URI=file:///opt/blfnav/deploy/dds/cyclonedds_loopback.xml
# The service to run is the command, e.g. `plant_sim --scenario ... --out /out`.
ENV PATH=/opt/blfnav/build/services:$PATH
