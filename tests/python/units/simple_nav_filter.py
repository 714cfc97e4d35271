"""A third-party navigation filter for the swap test: a first-order low-pass filter on each of
the 12 state channels, written independently of the project's sensor unit.

Inputs are the plant's 12 outputs by name, outputs `measured_<name>`: it takes the sensor unit's
place between plant and controller by the project's naming rule. Its outputs are updated in
doStep (pythonfmu declares no dependencies), so the controller reads the estimate of the
previous communication point.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real

STATES = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]


class simple_nav_filter(Fmi2Slave):
    author = "test suite"
    description = "first-order low-pass estimate of the AUV state"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in STATES:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in STATES:
            setattr(self, "measured_" + name, 0.0)
            self.register_variable(Real("measured_" + name, causality=Fmi2Causality.output))
        self.time_constant = 0.05
        self.register_variable(
            Real("time_constant", causality=Fmi2Causality.parameter,
                 variability=Fmi2Variability.tunable)
        )
        self.started = False

    def do_step(self, current_time, step_size):
        a = 1.0 - math.exp(-step_size / self.time_constant) if self.time_constant > 0 else 1.0
        for name in STATES:
            truth = getattr(self, name)
            old = getattr(self, "measured_" + name) if self.started else truth
            setattr(self, "measured_" + name, old + a * (truth - old))
        self.started = True
        return True
