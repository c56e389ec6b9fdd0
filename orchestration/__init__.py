"""The co-simulation master: system, master algorithm, recorders, command line."""
