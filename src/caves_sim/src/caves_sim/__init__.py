"""CAVES stub simulator: Fossen vehicle models, the tank, synthetic cameras and scenarios.

Every module but ``caves_sim.ros`` is pure Python (numpy, PyYAML; OpenCV for rendering) and runs
without ROS.
"""
