"""CAVES experiments: one simulated run (runner: roscore, sim.launch, the bag, its check and
metrics), campaigns of many (campaign: in process, ROS or on a Dask cluster) and the paper's
experiments with their claims checked (demo). Above both the simulation (caves_sim) and the
analysis (caves_analysis), which know nothing of it."""
