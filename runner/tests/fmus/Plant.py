"""First-order test plant for the runner's tests: x' = -a x + u.

Outputs depend on the state only. `do_step` uses the exact solution for an input held
constant over the step (zero-order hold), so the co-simulation result can be compared
with a closed-form recurrence.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class Plant(Fmi2Slave):
    description = "x' = -a x + u, exact zero-order-hold step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.u = 0.0
        self.a = 1.0
        self.x0 = 1.0
        self.steps = 0
        self.label = "plant"
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(
            Real("a", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(
            Real("x0", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )
        self.register_variable(
            Integer("steps", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete)
        )
        self.register_variable(
            String("label", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )

    def enter_initialization_mode(self):
        self.x = self.x0

    def exit_initialization_mode(self):
        # x0 may have been set in initialization mode.
        self.x = self.x0

    def do_step(self, current_time, step_size):
        a = self.a
        if a == 0.0:
            self.x += step_size * self.u
        else:
            e = math.exp(-a * step_size)
            self.x = e * self.x + (1.0 - e) * self.u / a
        self.steps += 1
        return True
