"""An F5 motor model from outside mns-drake: a fixed chain of states laid
evenly along each segment's duration (a "template" of the primitive).

Where TGAR-HMM grows its states by vigilance (Eqs 14-22), this model has
``n_states`` states and puts frame t of a T-frame segment in state
floor(t n / T); each state's Gaussian is the mean and spread (floored) of
the frames it got. Subclassing ``LeftToRightHMM`` gives resonance (Eq 15),
decoding and playback; the model only learns.

    mns-drake run scenarios/quick.yaml \\
        --plugin examples/template_motor_model.py \\
        --set '{f5: {model: !Plugin {name: template_hmm,
                                     settings: "{n_states: 6}"}}}'
"""

import dataclasses

import numpy as np

from mns_drake import plugins
from mns_drake.learning.gaussians import GaussianNodes
from mns_drake.learning.hmm import LeftToRightHMM


@dataclasses.dataclass
class TemplateSettings:
    n_states: int = 8


class TemplateHMM(LeftToRightHMM):
    """A left-to-right chain of ``n_states`` states at even phases."""

    def __init__(self, *, n_states=8, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-2):
        self.n_states = n_states
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor

    @property
    def gaussians(self) -> GaussianNodes:
        return self.nodes_

    def partial_fit(self, O):
        O = np.atleast_2d(np.asarray(O, float))
        k, dim = self.n_states, O.shape[1]
        if not self._fitted():
            self.nodes_ = GaussianNodes(dim, self.initial_covariance)
            self.sums_, self.squares_ = np.zeros((k, dim)), np.zeros((k, dim))
            self._phase_count = np.zeros(k, int)
            self.n_sequences_, self.n_samples_seen_ = 0, 0
            self.distance_sum_ = 0.0
        phase = np.minimum(np.arange(len(O)) * k // len(O), k - 1)
        np.add.at(self.sums_, phase, O)
        np.add.at(self.squares_, phase, O * O)
        np.add.at(self._phase_count, phase, 1)
        self.n_sequences_ += 1
        self.n_samples_seen_ += len(O)
        count = np.maximum(self._phase_count, 1)[:, None]
        means = self.sums_ / count
        variances = np.maximum(self.squares_ / count - means ** 2,
                               self.covariance_floor)
        self.nodes_.set(means, np.stack([np.diag(v) for v in variances]))
        self.distance_sum_ += float(np.linalg.norm(O - means[phase],
                                                   axis=1).sum())
        # Each state is held for its mean share of a segment.
        stay = self._phase_count / self.n_sequences_
        self.transmat_ = np.zeros((k, k))
        for i in range(k - 1):
            leave = 1.0 / max(stay[i], 1.0)
            self.transmat_[i, i], self.transmat_[i, i + 1] = 1 - leave, leave
        self.transmat_[-1, -1] = 1.0
        self.startprob_ = np.eye(k)[0]
        self.endprob_ = np.eye(k)[-1]
        self.start_counts_ = self.n_sequences_ * self.startprob_
        self.end_counts_ = self.n_sequences_ * self.endprob_
        return self


@plugins.register_motor_model("template_hmm", TemplateHMM,
                             settings=TemplateSettings)
def make_template_hmm(settings, *, vigilance, initial_covariance,
                      covariance_floor):
    return TemplateHMM(n_states=settings.n_states, vigilance=vigilance,
                       initial_covariance=initial_covariance,
                       covariance_floor=covariance_floor)
