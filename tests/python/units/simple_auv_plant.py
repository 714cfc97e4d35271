"""A third-party plant for the swap test: a simpler, decoupled torpedo-vehicle model written
independently of the project's generated 6-DOF code (REMUS-like numbers, neutrally buoyant,
no sway, heave or roll).

surge:  (m - X_udot) u' = thrust + X_uu u|u|
pitch:  (I_yy - M_qdot) q' = M_uuds u^2 ds + M_qq q|q| + M_uq u q - z_g W sin(theta)
yaw:    (I_zz - N_rdot) r' = N_uudr u^2 dr + N_rr r|r| + N_ur u r
kinematics: x' = u cos(theta) cos(psi), y' = u cos(theta) sin(psi), z' = -u sin(theta).
Integrated with RK4 in 0.01 s sub-steps.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Real

OUTPUTS = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]
INPUTS = ["thrust", "stern_plane", "rudder", "current_north", "current_east", "current_down"]

M_SURGE = 30.48 + 0.93
I_PITCH = 3.45 + 4.88
I_YAW = 3.45 + 4.88
X_UU, M_UUDS, N_UUDR = -1.62, -6.15, -6.15
M_QQ, N_RR, M_UQ, N_UR = -188.0, -94.0, -2.0, -2.0
ZG_W = 0.0196 * 299.0


def derivative(s, thrust, ds, dr):
    x, y, z, theta, psi, u, q, r = s
    du = (thrust + X_UU * u * abs(u)) / M_SURGE
    dq = (M_UUDS * u * u * ds + M_QQ * q * abs(q) + M_UQ * u * q - ZG_W * math.sin(theta)) / I_PITCH
    dr_ = (N_UUDR * u * u * dr + N_RR * r * abs(r) + N_UR * u * r) / I_YAW
    ct = math.cos(theta)
    return [u * ct * math.cos(psi), u * ct * math.sin(psi), -u * math.sin(theta), q, r / ct, du, dq, dr_]


class simple_auv_plant(Fmi2Slave):
    author = "test suite"
    description = "decoupled torpedo AUV (surge, pitch, yaw)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.z = 5.0

    def do_step(self, current_time, step_size):
        if current_time < 0.5 * step_size:
            # One message through the master's logger callback (masters must keep it valid).
            self.log(f"first step, h = {step_size} s")
        s = [self.x, self.y, self.z, self.theta, self.psi, self.u, self.q, self.r]
        n = max(1, int(round(step_size / 0.01)))
        h = step_size / n
        args = (self.thrust, self.stern_plane, self.rudder)
        for _ in range(n):
            k1 = derivative(s, *args)
            k2 = derivative([a + 0.5 * h * b for a, b in zip(s, k1)], *args)
            k3 = derivative([a + 0.5 * h * b for a, b in zip(s, k2)], *args)
            k4 = derivative([a + h * b for a, b in zip(s, k3)], *args)
            s = [a + h / 6.0 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
        self.x, self.y, self.z, self.theta, self.psi, self.u, self.q, self.r = s
        return True
