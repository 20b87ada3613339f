"""The flight-dynamics models: plants behind one Plant protocol, wind, faults, sensors (SI)."""
