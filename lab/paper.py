"""The paper's targets, one table for every report that sets a result beside them: per
part of the study (the FE reference, the calibration, the uniaxial test), the values the
paper states."""
from __future__ import annotations

PAPER = {"reference": {"specimen_elements": 91612, "energy": 0.151},
         "calibrate": {"runs": 36, "fit_a": 9.13, "fit_b": -2.55, "fit_r2": 0.967, "coordination_at_alpha_1": 5.0,
                       "max_error_uncorrected": 0.10},
         "ucs": {"particles": 13097, "youngs_modulus": 30e9, "poisson_ratio": 0.22, "fracture_degree": 0.042,
                 "crack_angle_deg": 64.0, "report_strain": 258e-6, "penetration": [1.53, 1.69],
                 "angle_to_mohr_coulomb_deg": 4.0, "mohr_coulomb_angle_deg": 60.0}}
# the fracture measures a uniaxial run's JSON sets beside its own (lab.compression.summarize)
UCS_FRACTURE = ("fracture_degree", "crack_angle_deg", "penetration", "report_strain", "mohr_coulomb_angle_deg")
