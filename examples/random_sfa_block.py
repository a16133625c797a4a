"""An STSp feature block from outside mns-drake: random projections of
the frame, then linear slow feature analysis on them.

    mns-drake run scenarios/quick.yaml --plugin examples/random_sfa_block.py \\
        --set '{stsp: {features: !Plugin {name: random_sfa,
                                          settings: "{n_projections: 64}"}}}'
"""

import dataclasses

import numpy as np

from mns_drake import plugins
from mns_drake.learning.inc_ksfa import IncrementalLinearSFA


@dataclasses.dataclass
class RandomSfaSettings:
    # Random directions the frame is projected on (then squashed by tanh).
    n_projections: int = 64
    seed: int = 0


class RandomProjectionSFA(IncrementalLinearSFA):
    """Linear SFA on tanh(P x): the expansion is a fixed random matrix."""

    def __init__(self, *, n_projections=64, seed=0, n_components=8,
                 whiten_tol=1e-3, max_rank=None):
        super().__init__(n_components=n_components, whiten_tol=whiten_tol,
                         max_rank=max_rank)
        self.n_projections = n_projections
        self.seed = seed

    def _expand(self, X):
        if not hasattr(self, "projection_"):
            rng = np.random.default_rng(self.seed)
            self.projection_ = rng.normal(
                0.0, 1.0 / np.sqrt(X.shape[1]),
                (X.shape[1], self.n_projections))
        return np.tanh(X @ self.projection_)


@plugins.register_features("random_sfa", RandomProjectionSFA,
                          settings=RandomSfaSettings)
def make_random_sfa(settings, *, n_components, whiten_tol):
    return RandomProjectionSFA(n_projections=settings.n_projections,
                               seed=settings.seed, n_components=n_components,
                               whiten_tol=whiten_tol)
