"""The JSBSim plant: the wrapper, aircraft wrapping, trim, identification."""
