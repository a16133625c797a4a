"""scikit-learn's conventions, for every estimator of mns_drake.learning:
hyper-parameters in the constructor, read back by get_params (never a
learned attribute or a private cache), set by set_params."""

import unittest

import numpy as np

from mns_drake.learning.fixed_hmm import FixedHMM
from mns_drake.learning.inc_ksfa import (
    IncrementalKernelSFA,
    IncrementalLinearSFA,
    IncrementalPCA,
)
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.learning.tgar_hmm import TGARHMM
from mns_drake.learning.tgarm import TGARM


def fitted():
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(40, 6))
    line = np.linspace(0, 1, 30)[:, None] * np.ones((1, 3))
    models = [IncrementalKernelSFA(n_components=3, max_dictionary=10),
              IncrementalLinearSFA(n_components=3),
              IncrementalPCA(n_components=3)]
    for m in models:
        m.partial_fit(X)
    models += [TGARM().partial_fit(line), TGARHMM().partial_fit(line),
               FixedHMM(n_states=3).partial_fit(line)]
    classes = MotorClasses()
    classes.learn_segment(line)
    memory = TGARAM()
    memory.memorize(line, "a")
    return models + [classes, memory]


class TestConventions(unittest.TestCase):
    def test_get_params_gives_the_constructor_its_arguments_back(self):
        for model in fitted():
            params = model.get_params()
            name = type(model).__name__
            self.assertTrue(params, name)
            self.assertFalse([k for k in params
                              if k.startswith("_") or k.endswith("_")], name)
            self.assertEqual(type(model)(**params).get_params(), params,
                             name)

    def test_set_params_sets_and_refuses_unknown_names(self):
        model = TGARM()
        self.assertIs(model.set_params(vigilance=0.5), model)
        self.assertEqual(model.get_params()["vigilance"], 0.5)
        with self.assertRaisesRegex(ValueError, "no parameter 'rho'.*"
                                    "vigilance"):
            model.set_params(rho=0.5)


if __name__ == "__main__":
    unittest.main()
