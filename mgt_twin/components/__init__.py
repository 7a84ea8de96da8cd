"""Physical component models of the MGT twin (plain numpy/numba, no ROS)."""
