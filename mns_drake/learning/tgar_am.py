"""TGAR-AM: the Topological Gaussian Adaptive Resonance Associative Memory.

Two layers (the paper's "Visuomotor Associative Memory", Algorithm 2,
Eqs 23-24):

- The memory layer holds one sub-network per class label: a TGARM whose
  nodes and temporal edges (with the transition structure of a TGAR-HMM,
  ``learning/tgar_hmm.py``) encode that label's sequences. A new label gets
  a new sub-network; learning one label never touches another's.
- The association layer has a node per class and directed edges from key
  class (e.g. a visual class) to response class (e.g. a motor class),
  counted over the pairs seen together.

Auto-associative recall (Algorithm 2). As printed, step 7 compares |V|^2
- 2 G_k(V) = |V - N_k|^2, a squared distance, with the vigilance rho of
Eq 23, a number in (0, 1): different units, and the sentence before Eq 23
says the opposite of step 7. The sound reading used here
(docs/paper_readings.md): a frame is recalled by a node when it passes
that node's vigilance test, exp(-1/2 d_M^2) >= rho, i.e. d_M^2 <= -2 ln
rho (the threshold of Eq 23 derived from vigilance; Mahalanobis under Y).
A *sequence* is recalled by the sub-network under which its frames,
aligned to the sub-network's temporal path (Viterbi, from a state where
its sequences start to one where they end), resonate best
(``TGARHMM.resonance``, the geometric mean of Eq 15 over the frames); its
first and last frames must pass that vigilance test against their states,
else the resonance is 0. Below ``recall_match`` (or with no memory) the
outcome is an explicit failure, ``FAILED``. Aligning the whole sequence
is what tells a raise from its lower: the same poses in the opposite
order have no path.

Vigilance per feature (``vigilance_features``, not in the paper). The
test d_M^2 <= -2 ln rho is on a squared distance that grows with the
number of features n (its mean is n for a frame from the node), so one
rho is stricter on longer vectors. With ``vigilance_features`` = m, each
rho (the memory's, and the end and path tests of a recall) is read as
stated for m features and a sub-network of n is held to rho^(n/m): the
same threshold on d_M^2 / n. Its resonance is reported as
resonance^(m/n), so ``recall_match`` and resonances of sub-networks of
different sizes compare alike. 0 (the default): every rho as given.
"""

from __future__ import annotations

import copy

import numpy as np

from mns_drake.learning.base import Estimator
from mns_drake.learning.hmm import best_resonance
from mns_drake.learning.tgar_hmm import TGARHMM

FAILED = None


class TGARAM(Estimator):
    """Memory layer (a sub-network per label) and association layer.

    Parameters
    ----------
    vigilance, initial_covariance, covariance_floor : of each sub-network's
        TGARM.
    recall_match : the resonance a sequence needs to be recalled.
    vigilance_features : the number of features each vigilance is stated
        for (see the module docstring; 0: as given).

    Attributes
    ----------
    memory_ : dict label -> TGARHMM sub-network.
    associations_ : dict key label -> dict response label -> count.
    """

    # A model saved before the field was added reads as 0.
    vigilance_features = 0

    def __init__(self, *, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-4, recall_match=0.3,
                 vigilance_features=0):
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor
        self.recall_match = recall_match
        self.vigilance_features = vigilance_features
        self.memory_ = {}
        self.associations_ = {}

    def sharing_copy(self, label) -> TGARAM:
        """A copy to learn ``label`` in while this memory stays as it was:
        ``label``'s sub-network and the association layer are copied, every
        other sub-network is shared (learning a label never touches
        another's). What a diagram's copy-on-write state needs: a deep
        copy of the whole memory at every pairing costs an association
        phase much of its time (docs/performance.md)."""
        other = copy.copy(self)
        other.memory_ = dict(self.memory_)
        if label in other.memory_:
            other.memory_[label] = copy.deepcopy(other.memory_[label])
        other.associations_ = {k: dict(v)
                               for k, v in self.associations_.items()}
        return other

    def memorize(self, V, label) -> None:
        """Learns a sequence of vectors V (rows) into ``label``'s
        sub-network, creating it for a new label."""
        V = np.atleast_2d(np.asarray(V, float))
        if not np.all(np.isfinite(V)) or len(V) < 2:
            raise ValueError("memorize: a sequence needs >= 2 finite rows")
        if label not in self.memory_:
            self.memory_[label] = TGARHMM(
                vigilance=self.vigilance ** self._exponent(V.shape[1]),
                initial_covariance=self.initial_covariance,
                covariance_floor=self.covariance_floor)
        self.memory_[label].partial_fit(V)

    def rememorize(self, label, sequences) -> None:
        """Replaces ``label``'s sub-network by one learned from
        ``sequences`` in order (e.g. after two of them turned out to be
        one); every other sub-network is left as it was."""
        sequences = [np.atleast_2d(np.asarray(V, float)) for V in sequences]
        if not sequences or any(len(V) < 2 or not np.all(np.isfinite(V))
                                for V in sequences):
            raise ValueError("rememorize: each sequence needs >= 2 finite "
                             "rows")
        self.memory_.pop(label, None)
        for V in sequences:
            self.memorize(V, label)

    def associate(self, key, response) -> None:
        """Adds (or strengthens) the edge key class -> response class."""
        responses = self.associations_.setdefault(key, {})
        responses[response] = responses.get(response, 0) + 1

    def recall_auto(self, V, *, labels=None, partial: bool = False,
                    end_vigilance: float | tuple[float, float] | None = None,
                    path_vigilance: float | None = None):
        """(label, resonance) of the sub-network that recalls sequence V,
        or (FAILED, best resonance) when none reaches ``recall_match``.

        ``labels`` restricts recall to those sub-networks (e.g. the visual
        classes of one view); ``partial``: V is the beginning of a sequence
        still under way (early recognition); ``end_vigilance``: the
        vigilance of the end frames' test in place of ``vigilance`` (a pair:
        one end's and the other's, ``LeftToRightHMM.resonance``);
        ``path_vigilance``: the whole path's too (``TGARHMM.resonance``)."""
        V = np.atleast_2d(np.asarray(V, float))
        memory = self.memory_ if labels is None else {
            k: self.memory_[k] for k in labels if k in self.memory_}
        if not memory or not np.all(np.isfinite(V)) or len(V) < 2:
            return FAILED, 0.0
        k = self._exponent(V.shape[1])
        label, score = best_resonance(
            memory, V, partial=partial,
            end_vigilance=_power(end_vigilance, k),
            path_vigilance=_power(path_vigilance, k))
        score = score ** (1.0 / k)
        if score < self.recall_match:
            return FAILED, score
        return label, score

    def _exponent(self, n: int) -> float:
        """The power a vigilance stated for ``vigilance_features`` takes
        on vectors of ``n`` features (1: as given)."""
        return n / self.vigilance_features if self.vigilance_features \
            else 1.0

    def recall_hetero(self, key):
        """The response class most often associated with ``key`` (FAILED if
        none)."""
        responses = self.associations_.get(key)
        if not responses:
            return FAILED
        return max(responses, key=responses.get)


def _power(rho, k: float):
    """rho (None, a number or a pair of them) to the power k."""
    if rho is None or k == 1.0:
        return rho
    if isinstance(rho, (tuple, list)):
        return tuple(r ** k for r in rho)
    return rho ** k
