"""``model::sensors::Gaussian`` (xorshift64* + Box-Muller), bit for bit: the generator of the
sensor unit and of the pure-Rust loop, ported for the tests that check the unit's readings
against it (the study engines fly noisy rows through the sensor unit itself)."""

import math

_MASK = (1 << 64) - 1


class Gaussian:
    def __init__(self, seed):
        self.state = ((int(seed) * 0x9E3779B97F4A7C15) & _MASK) | 1
        self.spare = None

    def _uniform(self):
        x = self.state
        x ^= x >> 12
        x ^= (x << 25) & _MASK
        x ^= x >> 27
        self.state = x
        bits = ((x * 0x2545F4914F6CDD1D) & _MASK) >> 11
        return (float(bits) + 0.5) / float(1 << 53)

    def sample(self):
        if self.spare is not None:
            s, self.spare = self.spare, None
            return s
        u1, u2 = self._uniform(), self._uniform()
        r = math.sqrt(-2.0 * math.log(u1))
        a = 2.0 * math.pi * u2
        self.spare = r * math.sin(a)
        return r * math.cos(a)
