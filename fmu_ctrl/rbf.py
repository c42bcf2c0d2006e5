"""The radial-basis-function network phi(x) of the adaptive gain."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class RBFNetwork:
    """Gaussian RBF layer with scalar-valued centres and one common width.

    Centre j has every one of its components equal to ``centres[j]``
    (DESIGN.md §2: centres evenly spread over the input span), so
    ``phi_j(x) = exp(-0.5 * ||x - centres[j] * 1||^2 / width^2)``.

    Parameters
    ----------
    centres : ndarray, shape (n_p,)
        The scalar value shared by all components of each centre.
    width : float
        Common width w of every node.
    """

    centres: NDArray[np.float64]
    width: float

    @classmethod
    def evenly_spaced(cls, nodes: int, span: tuple[float, float], width: float) -> "RBFNetwork":
        """Build the network with `nodes` centres on ``linspace(*span, nodes)``.

        Parameters
        ----------
        nodes : int
            Number of nodes n_p.
        span : tuple of float
            Lowest and highest centre value.
        width : float
            Common width.

        Returns
        -------
        RBFNetwork
        """
        return cls(np.linspace(span[0], span[1], nodes), float(width))

    @property
    def nodes(self) -> int:
        """Number of nodes n_p."""
        return int(self.centres.size)

    def activations(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return phi(x) for one input vector.

        Parameters
        ----------
        x : ndarray, shape (m,)
            Network input.

        Returns
        -------
        ndarray, shape (n_p,)
            Node activations in (0, 1].
        """
        # ||x - c 1||^2 = ||x||^2 - 2 c sum(x) + m c^2: one pass over x, not one per node.
        c = self.centres
        sq_dist = x @ x - 2.0 * c * x.sum() + x.size * c * c
        return np.exp(-0.5 / (self.width * self.width) * sq_dist)
