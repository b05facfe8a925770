# Real robots: on each robot host (the computer with the robot's Bluetooth/USB serial
# link), one hw_bridge + one learner for that robot; host networking so that every host
# of the swarm shares one ROS domain on the LAN. Per host, e.g.:
#   ROBOT_NAME=robot_2 BACKEND=epuck ROBOT_PORT=/dev/rfcomm2 \
#     docker compose -f docker/compose.robot.yaml up
# RUN_DIR holds the prepared run (params/learner.yaml and keys.txt, the swarm's per-robot
# keys (mode 0600, keep it secret), made once with
#   docker compose -f docker/compose.robot.yaml --profile prepare run --rm prepare
# and copied to every host) and receives records and checkpoints; CALIB_DIR holds
# <robot>.yaml calibration files from `calibrate`. On the tracking host, start the pose
# adapter with `--profile tracker` (it turns per-robot PoseStamped into /tracking/poses;
# edit its topic_pattern for your tracker).
#
# Restart policies: hw_bridge always comes back after a crash (on-failure; it reconnects
# to the robot by itself); the learner is restarted at most 5 times (exit 2, a corrupt
# checkpoint or bad parameters, would only fail again) and, with resume `auto` (the
# default), continues from its checkpoint; if its hw_bridge is gone for bridge_timeout_s
# it stops the wheels and exits 3, and is restarted once the bridge is back.
name: swarm-robot

x-ros: &ros
  image: swarm-learning:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-42}
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
    FASTDDS_BUILTIN_TRANSPORTS: UDPv4
  volumes:
    - ${RUN_DIR:-./run}:/runs/current
    - ${CALIB_DIR:-./calibration}:/calib:ro
  init: true
  stop_grace_period: 10s

services:
  prepare:
    <<: *ros
    profiles: [prepare]
    command: >-
      python3 -m swarm_pso_node.tools.run prepare --out /runs/current
      --config /ws/configs/${CONFIG:-smoke.yaml} --robots ${ROBOTS:-4} --world hardware

  hw_bridge:
    <<: *ros
    devices:
      - ${ROBOT_PORT:-/dev/rfcomm0}:/dev/robot
    restart: on-failure
    command: >-
      ros2 run hw_bridge hw_bridge --ros-args -r __ns:=/${ROBOT_NAME:-robot_0}
      -p backend:=${BACKEND:-epuck} -p port:=/dev/robot -p baud:=${BAUD:-115200}
      -p calibration:=/calib/${ROBOT_NAME:-robot_0}.yaml -p firmware:=${FIRMWARE:-3.0}
      -p keys_file:=/runs/current/keys.txt

  learner:
    <<: *ros
    depends_on: [hw_bridge]
    restart: on-failure:5
    command: >-
      ros2 run swarm_pso_node learner --ros-args -r __ns:=/${ROBOT_NAME:-robot_0}
      --params-file /runs/current/params/learner.yaml

  tracking:
    <<: *ros
    profiles: [tracker]
    restart: on-failure
    command: >-
      ros2 run hw_bridge pose_adapter --ros-args -p num_robots:=${ROBOTS:-4}
      -p topic_pattern:=/vrpn_mocap/{robot}/pose
