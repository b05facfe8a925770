# Swarm learning on ROS 2 Jazzy: one image for the sim bridge, the learners and the
# hardware bridge. Build from the repository root (the build context):
#   docker build -f docker/Dockerfile -t swarm-learning:jazzy .
# Everything ROS comes from the distribution's apt packages (ros2 topic, launch, SROS2
# included), unlike the PyPI-wheel venv used for development (docs/architecture.md section 2).
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# python3-serial: hw_bridge; numpy/yaml/matplotlib: learning library and run outputs.
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        python3-colcon-common-extensions \
        python3-matplotlib \
        python3-numpy \
        python3-pip \
        python3-serial \
        python3-yaml \
    && rm -rf /var/lib/apt/lists/*

# PyBullet is not packaged by Ubuntu; same pin as requirements.txt. Ubuntu 24.04 marks
# the system Python as externally managed, hence the flag (this image is single-purpose).
RUN pip3 install --no-cache-dir --break-system-packages pybullet==3.2.7

WORKDIR /ws
COPY msgs src/swarm_msgs
COPY swarm_pso_node src/swarm_pso_node
COPY sim_bridge src/sim_bridge
COPY hw_bridge src/hw_bridge
COPY swarm_bringup src/swarm_bringup
COPY configs /ws/configs
COPY docker/entrypoint.sh /entrypoint.sh

RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_cohesion+ \
    && rm -rf build log \
    && chmod +x /entrypoint.sh

# Containers of one swarm find each other over UDP; shared memory does not cross
# container boundaries (Fast DDS would try it and lose data).
ENV FASTDDS_BUILTIN_TRANSPORTS=UDPv4

ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
