"""Start-up shared by the CAVES nodes: the validated configuration and the robot's frame names."""
import sys

import rospy
import rospy.impl.simtime

from caves_common.config import ConfigError, VetConfig, parse_config
from caves_control.connectivity import check_connectivity


def load_validated_config() -> VetConfig:
    """~vet (config/vet.yaml loaded with rosparam), ~robot and ~parameter_set, validated, with the
    connectivity check; on any error the node logs it and exits with status 1."""
    try:
        if not rospy.has_param("~vet"):
            raise ConfigError("~vet: missing; load config/vet.yaml into the node's ~vet namespace")
        config = parse_config(rospy.get_param("~vet"))
        config.robot(rospy.get_param("~robot", "")).check_namespace(rospy.get_namespace(),
                                                                    "the node runs in")
        parameter_set = rospy.get_param("~parameter_set", "sim")
        check_connectivity(config, parameter_set)
    except ConfigError as error:
        rospy.logfatal("configuration refused: %s", error)
        sys.exit(1)
    rospy.set_param("~resolved_parameter_set", parameter_set)
    return config


def release_clock() -> None:
    """Stop receiving /clock, for a node whose work is done at start-up (latched outputs) or that
    publishes /clock itself. Under /use_sim_time every rospy node receives every /clock message:
    in the lockstep simulation 30 per simulated second, about 600 per wall second, each a send for
    the physics node and a deserialisation here. A no-op without /use_sim_time. (rospy keeps the
    subscription in rospy.impl.simtime._clock_sub; ROS 1 is frozen, so is this name.)"""
    sub = getattr(rospy.impl.simtime, "_clock_sub", None)
    if sub is not None:
        sub.unregister()
        rospy.impl.simtime._clock_sub = None
