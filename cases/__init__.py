"""The runs a user starts and the `brittle` command line."""
