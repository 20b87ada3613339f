"""The `ftcbed` command line: ftcbed.cli.main (main, build_parser), one module per command.

Each command module imports ftcbed's flying, plotting and telemetry modules inside its
handler, not at the top: `ftcbed --help` imports every command module, and `--help`,
`validate` and `list` must import no scipy, matplotlib, pymavlink, jsbsim or numba (the
start-up budget: bench/bench_startup.py, tests/test_open_testbed.py)."""
