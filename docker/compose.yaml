# Simulated swarm: one sim bridge and N = 4 learners, each in its own container, on one
# network and one ROS domain. From the repository root:
#   docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml exec bridge ros2 topic hz /clock
# The one-shot `prepare` service resolves the experiment (CONFIG, 4 robots) into the
# parameter files every node reads from the shared `runs` volume. For another N, change
# --robots and add/remove robot_<k> services (each needs its own namespace).
#
# Restart policies (what happens when something dies):
#  * prepare: never (a one-shot; a bad config must stop the swarm, not loop).
#  * bridge: on-failure, so a crashed bridge comes back (a fresh arena). The learners
#    notice (no readings for bridge_timeout_s, or the step counter went back), stop their
#    wheels and exit 3; they are restarted too and resume from their checkpoints. A bridge
#    that exits 0 (max_steps, docker stop) stays down.
#  * robot_<k>: on-failure, at most 5 times (exit 2, a corrupt checkpoint or a bad
#    parameter, would fail again each time). The learner's resume defaults to `auto`: a
#    restarted learner continues from its checkpoint and never records an iteration twice.
name: swarm

x-ros: &ros
  image: swarm-learning:jazzy
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-42}
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
    FASTDDS_BUILTIN_TRANSPORTS: UDPv4
  networks: [swarm]
  volumes:
    - runs:/runs
  init: true            # forwards SIGTERM to the node: wheels stop, checkpoint, exit 0
  stop_grace_period: 10s

x-learner: &learner
  <<: *ros
  depends_on:
    prepare:
      condition: service_completed_successfully
  restart: on-failure:5   # resume: auto, a restarted learner continues from its checkpoint

services:
  prepare:
    <<: *ros
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: >-
      python3 -m swarm_pso_node.tools.run prepare --out /runs/current
      --config /ws/configs/${CONFIG:-smoke.yaml} --robots 4
    restart: "no"

  bridge:
    <<: *ros
    depends_on:
      prepare:
        condition: service_completed_successfully
    restart: on-failure
    command: ros2 run sim_bridge bridge --ros-args --params-file /runs/current/params/bridge.yaml

  robot_0:
    <<: *learner
    command: >-
      ros2 run swarm_pso_node learner --ros-args -r __ns:=/robot_0
      --params-file /runs/current/params/learner.yaml
  robot_1:
    <<: *learner
    command: >-
      ros2 run swarm_pso_node learner --ros-args -r __ns:=/robot_1
      --params-file /runs/current/params/learner.yaml
  robot_2:
    <<: *learner
    command: >-
      ros2 run swarm_pso_node learner --ros-args -r __ns:=/robot_2
      --params-file /runs/current/params/learner.yaml
  robot_3:
    <<: *learner
    command: >-
      ros2 run swarm_pso_node learner --ros-args -r __ns:=/robot_3
      --params-file /runs/current/params/learner.yaml

networks:
  swarm: {}

volumes:
  runs: {}
