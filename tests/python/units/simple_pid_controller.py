"""A third-party controller for the swap test: plain PID loops, written independently of the
project's controller. It holds a depth, a heading and a speed (no path following).

Inputs are the plant's 12 outputs by name; outputs are the plant's inputs by name, so it
connects to auv_plant by name like the project's own controller.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real

STATES = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]


class simple_pid_controller(Fmi2Slave):
    author = "test suite"
    description = "depth / heading / speed PID for a torpedo AUV"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in STATES:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.depth_ref = 10.0
        self.heading_ref = 0.5
        self.speed_ref = 1.5
        for name in ["depth_ref", "heading_ref", "speed_ref"]:
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )
        self.thrust = 0.0
        self.stern_plane = 0.0
        self.rudder = 0.0
        for name in ["thrust", "stern_plane", "rudder"]:
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self.depth_integral = 0.0
        self.speed_integral = 0.0

    def do_step(self, current_time, step_size):
        if current_time < 0.5 * step_size:
            # One message through the master's logger callback (masters must keep it valid).
            self.log(f"first step, h = {step_size} s")
        limit = math.radians(13.6)
        # Speed: PI on thrust.
        e_u = self.speed_ref - self.u
        self.speed_integral += e_u * step_size
        self.thrust = min(10.0, max(0.0, 3.86 + 8.0 * e_u + 1.0 * self.speed_integral))
        # Depth: outer PI to a pitch command, inner PD to the stern plane.
        e_z = self.depth_ref - self.z
        if self.u > 0.5:
            self.depth_integral += e_z * step_size
        theta_ref = max(-0.4, min(0.4, -(0.15 * e_z + 0.01 * self.depth_integral)))
        stern = -(2.0 * (theta_ref - self.theta) - 1.5 * self.q)
        self.stern_plane = max(-limit, min(limit, stern))
        # Heading: PD to the rudder.
        e_psi = math.atan2(math.sin(self.heading_ref - self.psi), math.cos(self.heading_ref - self.psi))
        rudder = -(1.5 * e_psi - 1.0 * self.r)
        self.rudder = max(-limit, min(limit, rudder))
        return True
