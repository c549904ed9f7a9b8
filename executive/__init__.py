"""The `executive` command: run, validate, show, inspect, schema, calibrate,
sweep and bench."""
