"""Scoring a phase against the truth, one table a module.

- ``truth``: the joint-based true primitives every table is scored against;
- ``segmentation``: Table 1 (STSp's found primitives, per view and action);
- ``motor``: F5's motor classes (Figs 13-14) and what the association
  phase memorized;
- ``recall``: Table 2 (recall per view), the noise curve (Fig 15), early
  recognition and imitation;
- ``metrics``: the pure numpy measures these use.
"""
