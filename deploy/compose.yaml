# The five services, one container each, flying Scenario 3 in lockstep.
# Untested on the development machine (no Docker engine there); `docker-compose config` passes.
# network_mode: host keeps every container on the host's loopback, which is where the shipped
# DDS configs (deploy/dds/) pin both vendors: nothing leaves the machine.
x-service: &service
  image: blfnav:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  network_mode: host
  ipc: host
  volumes:
    - ../out/compose:/out
  environment:
    BLF_DDS_VENDOR: ${BLF_DDS_VENDOR:-fastdds}

services:
  plant_sim:
    <<: *service
    command: [plant_sim, --scenario, deploy/scenarios/s3_start_inside.yaml, --mode, lockstep, --out, /out]
  perception:
    <<: *service
    command: [perception, --scenario, deploy/scenarios/s3_start_inside.yaml, --mode, lockstep, --out, /out]
  position_control:
    <<: *service
    command: [position_control, --scenario, deploy/scenarios/s3_start_inside.yaml, --mode, lockstep, --out, /out]
  attitude_control:
    <<: *service
    command: [attitude_control, --scenario, deploy/scenarios/s3_start_inside.yaml, --mode, lockstep, --out, /out]
  mixer:
    <<: *service
    command: [mixer, --scenario, deploy/scenarios/s3_start_inside.yaml, --mode, lockstep, --out, /out]
