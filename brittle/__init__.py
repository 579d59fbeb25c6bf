"""Shared base of the brittle framework: input checks and atomic file output.

dem, fem, coupling, calibration and cases may import from here; this package
imports none of them.
"""
__version__ = "0.1.0"
