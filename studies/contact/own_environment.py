"""A plane with Coulomb friction written as an environment of one's own: the protocol of
stewart_pin.simulation.environment_plugin (wrench, initial_state, advance, xe, linearize) in
a few lines, the same model as the built-in kind = "plane" (a clipped Kelvin-Voigt normal
force, a stick-point anchor dragged to the friction cone's edge); its normal and in_contact
give it the contact figures and verdicts a plane has."""

import numpy as np


class OwnPlane:
    def __init__(self, normal=(0.0, 0.0, -1.0), point=(0.0, 0.0, 0.5), Ke=1e5, Be=50.0, friction=0.0):
        self.normal = self.n = np.asarray(normal, float) / np.linalg.norm(normal)
        self.p0, self.Ke, self.Be, self.mu = np.asarray(point, float), float(Ke), float(Be), float(friction)
        self.xe = np.r_[self.p0, np.zeros(3)]

    def normal_force(self, x, xd):
        return max(0.0, self.Ke * self.n @ (self.p0 - x[:3]) - self.Be * self.n @ xd[:3])

    def in_contact(self, x, xd):
        return self.normal_force(x, xd) > 0

    def initial_state(self):
        return np.zeros(4)                                  # [stuck, anchor x, y, z]

    def wrench(self, x, xd, state):
        fn, n = self.normal_force(x, xd), self.n
        f = fn * n
        if fn > 0 and self.mu > 0 and state[0] > 0:
            e, v = x[:3] - state[1:], xd[:3]
            spring = self.Ke * (e - n * (n @ e)) + self.Be * (v - n * (n @ v))
            size = np.linalg.norm(spring)
            f = f - spring * min(1.0, self.mu * fn / size if size > 0 else 1.0)
        return np.r_[f, np.zeros(3)]

    def advance(self, state, x, xd):
        fn, p = self.normal_force(x, xd), x[:3]
        if fn <= 0:
            return np.zeros(4)
        if state[0] <= 0:
            return np.r_[1.0, p]
        e = p - state[1:]
        e = e - self.n * (self.n @ e)
        size = self.Ke * np.linalg.norm(e)
        return state if size <= self.mu * fn else np.r_[1.0, p - e * (self.mu * fn / size)]

    def linearize(self, x, xd):
        nn = np.outer(self.n, self.n)
        t = np.eye(3) - nn if self.mu > 0 else np.zeros((3, 3))
        K, B = np.zeros((6, 6)), np.zeros((6, 6))
        K[:3, :3], B[:3, :3] = self.Ke * (nn + t), self.Be * (nn + t)
        return K, B
