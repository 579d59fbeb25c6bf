"""The laboratory: specimens, test procedures (compression, biaxial, notched tension),
ensembles over packings and their statistics, the paper's targets. Uses calibration,
coupling, dem and fem; the commands in cases use it."""
