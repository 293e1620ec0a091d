"""CAVES stub simulator: Fossen vehicle models, the tank, synthetic cameras and scenarios.

Every module but ``caves_sim.ros`` runs without ROS: Python (numpy, PyYAML; OpenCV for rendering)
and the vehicles' dynamics in C++ (src/fossen.cpp, built with the workspace, loaded by ctypes).
Experiments (runs, campaigns, the demo) are caves_experiments, above this package.
"""
