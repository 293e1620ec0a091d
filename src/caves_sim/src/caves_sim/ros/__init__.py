"""rospy shells of the simulator."""
