"""Calibration: strain-energy equivalence, fits, the five conditions, G_f back-analysis."""
