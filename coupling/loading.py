"""The loading of a scene: a pressure, a prescribed velocity or a servo on the top platen
(or the top particles without platens), ramped linearly. Signs: a pressure > 0
compresses; a velocity < 0 compresses."""
from __future__ import annotations

from dataclasses import dataclass

from brittle import checks

MIN_PRESSURE = 1e3  # Pa: a smaller load is a pressure in MPa or kPa given as Pa


def _check_ramp(load):
    checks.positive_int("ramp_steps", load.ramp_steps, minimum=0)
    checks.non_negative("ramp_time", load.ramp_time)
    if load.ramp_steps and load.ramp_time:
        raise checks.InputError(f"ramp_steps={load.ramp_steps!r} and ramp_time={load.ramp_time!r}: "
                                "give the ramp in steps or in seconds, not both")


@dataclass(frozen=True)
class Pressure:
    """Uniform pressure [Pa, > 0 compresses] on the top platen's outer face (or on the
    top particles without platens), ramped linearly over ramp_steps, or over ramp_time
    seconds (int(ramp_time/dt) steps of the scene's dt; not both)."""
    value: float
    ramp_steps: int = 0
    ramp_time: float = 0.0

    def __post_init__(self):
        if checks.finite("value", self.value) == 0.0:
            raise checks.InputError("value=0.0: a Pressure load needs a non-zero pressure (> 0 compresses)")
        checks.physical("value", self.value, "pressure")
        if abs(self.value) < MIN_PRESSURE:
            checks.warn(f"Pressure value={self.value!r} Pa: below {MIN_PRESSURE:g} Pa, nothing against a rock's MPa "
                        "stiffness and strength; MPa or kPa meant as Pa? (values are Pa: 1 MPa is 1e6)")
        _check_ramp(self)


@dataclass(frozen=True)
class Velocity:
    """Prescribed y velocity [m/s] of the top platen (or top particles); negative
    compresses; ramped linearly over ramp_steps, or over ramp_time seconds (as Pressure)."""
    value: float
    ramp_steps: int = 0
    ramp_time: float = 0.0

    def __post_init__(self):
        checks.finite("value", self.value)
        _check_ramp(self)


@dataclass(frozen=True)
class Servo:
    """Top platen (or top particles) driven at v = clip(-gain (stress - measured), +-max_velocity)
    [m/s], updated every `every` steps from the bottom reaction: holds a target
    compressive stress [Pa]. gain [m/s/Pa]; stable for gain E dt every / H < 1."""
    stress: float
    gain: float
    every: int = 50
    max_velocity: float = 1.0

    def __post_init__(self):
        checks.positive("servo stress", self.stress)
        checks.positive("servo gain", self.gain)
        checks.positive_int("servo every", self.every)
        checks.positive("servo max_velocity", self.max_velocity)
