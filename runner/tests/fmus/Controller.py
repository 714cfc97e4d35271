"""Proportional test controller for the runner's tests: u = k (ref - x).

The output u depends directly on the input x (feed-through): a Gauss-Seidel master must
read the plant's x before it reads the controller's u at the same communication point.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class Controller(Fmi2Slave):
    description = "u = k (ref - x), direct feed-through"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._x = 0.0
        self.k = 2.0
        self.ref = 1.0
        self.mode = 1
        self.register_variable(
            Real("x", causality=Fmi2Causality.input, getter=lambda: self._x, setter=self._set_x)
        )
        self.register_variable(Real("u", causality=Fmi2Causality.output, getter=self._u))
        self.register_variable(
            Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(
            Real("ref", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(
            Integer("mode", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )

    def _set_x(self, value):
        self._x = value

    def _u(self):
        if self.mode == 0:
            return 0.0
        return self.k * (self.ref - self._x)

    def do_step(self, current_time, step_size):
        return True
