"""Control laws, observers, filters and baselines: pure computation, no I/O, no jsbsim."""
