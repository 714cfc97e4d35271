"""A unit that fails on purpose, for the runner's error tests.

Once the communication point reaches `fail_at`, `do_step` logs an error message and
returns False, which pythonfmu reports as fmi2Discard, or, with `raise_error = 1`,
raises, which pythonfmu reports as fmi2Fatal.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status


class Faulty(Fmi2Slave):
    description = "fails at t >= fail_at"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.fail_at = 0.3
        self.raise_error = 0
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(
            Real("fail_at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )
        self.register_variable(
            Integer(
                "raise_error", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed
            )
        )

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_at - 1e-9:
            self.log(f"boom: asked to fail at t = {current_time}", Fmi2Status.error)
            if self.raise_error:
                raise RuntimeError("kaboom")
            return False
        self.y = current_time + step_size
        return True
