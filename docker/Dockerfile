# RABBIT on the official ROS 2 Jazzy image: the same steps CI runs, with the system ROS
# (ros2cli, rosbag2, launch) in place of the PyPI wheels.
#
#   docker build -f docker/Dockerfile -t rabbit-hzd .
#   docker run --rm rabbit-hzd            # builds nothing more, runs the test suite
#   docker run --rm -it rabbit-hzd bash -lc 'ros2 run rabbit_control estimator --ros-args -p use_sim_time:=true'
#
# Not built on the project's own machines (no Docker engine there); kept to the steps
# of tools/bootstrap.sh so the two cannot drift far: see README, "Docker".
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp

RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-numpy python3-scipy python3-matplotlib python3-yaml python3-pytest python3-sympy \
      ros-jazzy-rosbag2-storage-mcap ros-jazzy-pinocchio \
      python3-colcon-common-extensions \
    && rm -rf /var/lib/apt/lists/*
# The Python packages without a Debian/ROS package, at the versions of tools/requirements.lock.
COPY tools/requirements.lock /tmp/requirements.lock
RUN pip3 install --no-deps $(grep -E '^(mcap|mcap-ros2-support)==' /tmp/requirements.lock)

WORKDIR /rabbit
COPY . /rabbit
RUN source /opt/ros/jazzy/setup.bash && cd rabbit_ws && \
    colcon build --symlink-install --cmake-args -DBUILD_TESTING=OFF

# env.sh is for the wheel-based venv; in the image the system ROS plus the overlay is the environment.
RUN echo 'source /opt/ros/jazzy/setup.bash && source /rabbit/rabbit_ws/install/setup.bash' >> /root/.bashrc
CMD ["bash", "-lc", "source /opt/ros/jazzy/setup.bash && source rabbit_ws/install/setup.bash && python3 -m pytest"]
