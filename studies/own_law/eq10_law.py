"""Eq. 10 of the paper written as a law of one's own, from its equation and the context only.

    tau = Kv ld + Kp (l - l0) + Kf (Fe - Fd) - Dbar^-1 Fe + tau0

    Kv = Dbar^-1 (Cbar - Mbar Mx^-1 Bx) J^-1
    Kp = Dbar^-1 (Gbar - Mbar Mx^-1 Kx) J^-1
    Kf = Dbar^-1 Mbar Mx^-1

(Eq. 3's terms at x0 from context.linearization, Eq. 4's impedance from context.impedance.)
"""

import numpy as np


class Eq10:
    label = "Eq. 10 (plug-in)"

    def __init__(self, context, stiffness_scale=1.0):
        lin, imp = context.linearization, context.impedance
        Dinv, Jinv = np.linalg.inv(lin.Dbar), np.linalg.inv(lin.J)
        MMx = lin.Mbar / imp.Mx  # Mbar Mx^-1 (Mx diagonal: divide the columns)
        Kx = stiffness_scale * imp.Kx
        self.Kv = Dinv @ (lin.Cbar - MMx * imp.Bx) @ Jinv
        self.Kp = Dinv @ (lin.Gbar - MMx * Kx) @ Jinv
        self.Kf = Dinv @ MMx
        self.Dinv, self.tau0 = Dinv, lin.tau0
        self.Fd, self.l0 = context.Fd, context.l0

    def step(self, m):
        return (self.Kv @ m.ld + self.Kp @ (m.l - self.l0) + self.Kf @ (m.Fe - self.Fd)
                - self.Dinv @ m.Fe + self.tau0)

    def linear_form(self, m):
        """d tau / d(x, xd, l, ld, Fe): exact, the law is linear."""
        D = np.zeros((6, 30))
        D[:, 12:18], D[:, 18:24], D[:, 24:30] = self.Kp, self.Kv, self.Kf - self.Dinv
        return D
