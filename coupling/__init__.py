"""Coupling of dem and fem: particle-platen interface, the Scene, loading control, coupled
time loop and static solve."""
