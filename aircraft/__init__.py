"""Package data: the JSBSim aircraft, engine and system files ftcbed flies (no code)."""
