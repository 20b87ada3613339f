"""Many flights: campaign files, fault suites, the run store, executors, tables, figures."""
