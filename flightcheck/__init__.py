"""Flight check: fly planned paths in JSBSim."""
