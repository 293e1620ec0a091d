"""CAVES's shared ROS-free core, as tf2 sits beside tf2_ros: typed reading of configuration trees
(validation), angles, frames and the pinhole camera, and the VET configuration with each robot's
identity (config: ROBOTS, namespaces, tag ids, mountings, limits). Every other CAVES package
depends on it, declared; it depends on nothing of CAVES."""
