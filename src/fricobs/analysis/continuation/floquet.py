"""Floquet multipliers of a periodic orbit: stability and the quality figure of the computation.

The eigenvalues of the monodromy matrix ``Phi(T)`` of the variational equation
``Phi' = A(t) Phi`` are the Floquet multipliers. One of them is exactly 1 for an
autonomous system (the direction along the orbit); its computed distance from 1
measures how well orbit and variational equation were resolved. The orbit is
stable if every other multiplier lies inside the unit circle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POOR = 1e-4
"""A trivial multiplier farther than this from 1 flags the point as poorly resolved."""


@dataclass
class Multipliers:
    values: np.ndarray  # complex, trivial multiplier first, then by decreasing modulus
    trivial_error: float  # |mu_trivial - 1|

    @property
    def nontrivial(self) -> np.ndarray:
        return self.values[1:]

    @property
    def unstable(self) -> int:
        """How many nontrivial multipliers lie outside the unit circle."""
        return int(np.sum(np.abs(self.nontrivial) > 1.0))

    @property
    def stable(self) -> bool:
        return self.unstable == 0

    @property
    def poor(self) -> bool:
        return self.trivial_error > POOR

    @property
    def leading(self) -> complex:
        """The nontrivial multiplier of largest modulus."""
        return complex(self.nontrivial[0]) if self.nontrivial.size else complex(0.0)


def multipliers(monodromy: np.ndarray) -> Multipliers:
    """Sort the eigenvalues of a monodromy matrix: the one nearest 1 is the trivial multiplier."""
    mu = np.linalg.eigvals(monodromy).astype(complex)
    k = int(np.argmin(np.abs(mu - 1.0)))
    rest = np.delete(mu, k)
    rest = rest[np.argsort(-np.abs(rest), kind="stable")]
    return Multipliers(np.concatenate([[mu[k]], rest]), float(abs(mu[k] - 1.0)))


def crossing(before: Multipliers, after: Multipliers) -> str | None:
    """How stability changed between two points: ``fold``, ``period_doubling``, ``torus`` or None.

    The multiplier that crossed the unit circle is taken as the one just outside
    it on the more unstable side; its argument tells the kind.
    """
    if before.unstable == after.unstable:
        return None
    side = before if before.unstable > after.unstable else after
    out = side.nontrivial[np.abs(side.nontrivial) > 1.0]
    mu = complex(out[np.argmin(np.abs(out))])
    if abs(mu.imag) > 1e-6 * abs(mu):
        return "torus"
    return "fold" if mu.real > 0 else "period_doubling"
