"""F5's repertoire: one primitive model per motor class.

A new segment joins the class under which its Viterbi path resonates best:
its score is the match (Eq 15) of the segment's frames with the states of
their path, the path constrained to start where the class starts and end
where it ends (the geometric mean over frames), and its first and last
frames must pass vigilance against the class's first and last states
(``hmm.LeftToRightHMM.resonance``). A score below ``class_match`` founds a
new class. Classes never share nodes, so learning one never disturbs
another.
"""

from __future__ import annotations

import numpy as np

from mns_drake.learning.base import Estimator
from mns_drake.learning.fixed_hmm import FixedHMM
from mns_drake.learning.hmm import LeftToRightHMM, best_resonance
from mns_drake.learning.tgar_hmm import TGARHMM


class MotorClasses(Estimator):
    """F5's repertoire: one TGAR-HMM per motor class (see the module).

    Parameters
    ----------
    class_match : the resonance a segment needs to join a class.
    model : "tgar_hmm" (the paper), "fixed_hmm" (the ablation,
        ``learning/fixed_hmm.py``, with ``n_states``, ``n_iter`` and
        ``tol``) or "plugin": the motor model registered as ``plugin``
        (``plugins.registry``, its settings the YAML ``plugin_settings``).
    The rest are those of ``TGARHMM``.

    Attributes
    ----------
    classes_ : list of TGARHMM (or FixedHMM).
    segment_classes_ : the class of each segment learned, in order.
    """

    def __init__(self, *, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-4, pi0=0.1, a0=0.1, class_match=0.3,
                 model="tgar_hmm", n_states=10, n_iter=15, tol=1e-2,
                 plugin="", plugin_settings=""):
        if model not in ("tgar_hmm", "fixed_hmm", "plugin"):
            raise ValueError(f"model must be 'tgar_hmm', 'fixed_hmm' or "
                             f"'plugin', not {model!r}")
        self.model = model
        self.plugin = plugin
        self.plugin_settings = plugin_settings
        self.n_states = n_states
        self.n_iter = n_iter
        self.tol = tol
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor
        self.pi0 = pi0
        self.a0 = a0
        self.class_match = class_match
        self.classes_ = []
        self.segment_classes_ = []

    def _new_model(self) -> LeftToRightHMM:
        common = dict(vigilance=self.vigilance,
                      initial_covariance=self.initial_covariance,
                      covariance_floor=self.covariance_floor)
        if self.model == "plugin":
            from mns_drake.plugins.registry import make_block
            return make_block("motor_model", self.plugin,
                              self.plugin_settings, field="f5.model",
                              **common)
        if self.model == "fixed_hmm":
            return FixedHMM(n_states=self.n_states, n_iter=self.n_iter,
                            tol=self.tol, **common)
        return TGARHMM(pi0=self.pi0, a0=self.a0, **common)

    def classify(self, O) -> tuple[int, float]:
        """(class, resonance) of a segment; class -1 if none resonates."""
        O = np.atleast_2d(np.asarray(O, float))
        c, score = best_resonance(dict(enumerate(self.classes_)), O)
        if c is None or score < self.class_match:
            return -1, score
        return c, score

    def learn_segment(self, O) -> int:
        """Learns one segment into its class (or a new one); returns it."""
        O = np.atleast_2d(np.asarray(O, float))
        if not np.all(np.isfinite(O)) or len(O) < 2:
            raise ValueError("learn_segment: a segment needs >= 2 finite "
                             "frames")
        c, _ = self.classify(O)
        if c < 0:
            self.classes_.append(self._new_model())
            c = len(self.classes_) - 1
        self.classes_[c].partial_fit(O)
        self.segment_classes_.append(c)
        return c

    @property
    def n_nodes_(self) -> int:
        return sum(m.n_states_ for m in self.classes_)

    @property
    def n_samples_seen_(self) -> int:
        return sum(m.n_samples_seen_ for m in self.classes_)

    def compression_ratio(self) -> float:
        """CR = samples / nodes (Eq 25)."""
        return self.n_samples_seen_ / max(self.n_nodes_, 1)

    def generalization_error(self) -> float:
        """Mean distance of the samples learned to their winning nodes."""
        total = sum(m.distance_sum_ for m in self.classes_)
        return total / max(self.n_samples_seen_, 1)
