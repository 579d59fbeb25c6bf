"""The run protocol of an explicit run, shared by dem.Simulation and coupling's CoupledRun:
advance a number of steps or up to a time, record the ledger every k steps, call back and
show progress at each record.

A class using it provides `advance(nsteps)`, `dt`, `clock()` (the simulated time [s])
and `record()` (one row of the history: a dict of numbers).
"""
from __future__ import annotations

import numpy as np

from brittle import checks


class RunProtocol:
    def run(self, steps=None, *, until=None, record_every=0, callback=None, progress=None):
        """Advance `steps` steps, or until the simulated time `until` [s]. With record_every
        = k > 0 the history is recorded every k steps (record()) and returned as a dict of
        arrays; callback(self) is called at every record; `progress` is a tqdm-like object."""
        if (steps is None) == (until is None):
            raise checks.InputError(f"steps={steps!r}, until={until!r}: give exactly one")
        if steps is None:
            until = checks.finite("until", until)
            if until < self.clock():
                raise checks.InputError(f"until={until!r} s is before the run's time {self.clock()!r} s")
            steps = int(np.ceil((until - self.clock()) / self.dt))
        steps = checks.positive_int("steps", steps, minimum=0)
        record_every = checks.positive_int("record_every", record_every, minimum=0)
        chunk = record_every if record_every > 0 else max(steps, 1)
        rows, done = [], 0
        while done < steps:
            n = min(chunk, steps - done)
            self.advance(n)
            done += n
            if record_every > 0:
                rows.append(self.record())
                if callback is not None:
                    callback(self)
            if progress is not None:
                progress.update(n)
        if record_every > 0:
            return {k: np.array([row[k] for row in rows]) for k in rows[0]} if rows else {}
        return None
