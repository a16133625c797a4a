"""A whole area from outside mns-drake: AIP that answers only confident
recalls.

The paper's AIP answers every unit STSa recalls with its motor class. This
one refuses (answers "failed") when STSa's confidence, the resonance of
Eq 15, is below ``min_confidence``: fewer wrong answers on a perspective
never trained, at the price of some right ones. It is the shipped block
with one method changed, so it keeps the contract
(``mns_drake/areas/contracts.py``) by construction.

    mns-drake run scenarios/quick.yaml --plugin examples/confident_aip.py \\
        --set '{area_blocks: {aip: {name: confident_aip,
                                    settings: "{min_confidence: 0.05}"}}}'
"""

import dataclasses

from mns_drake import plugins
from mns_drake.areas.aip import AIP


@dataclasses.dataclass
class ConfidentSettings:
    min_confidence: float = 0.05


class ConfidentAIP(AIP):
    def __init__(self, *, min_confidence=0.05, **kwargs):
        self.min_confidence = min_confidence
        super().__init__(**kwargs)

    def motor_class(self, context, unit, confidence):
        if confidence < self.min_confidence:
            return -1
        return super().motor_class(context, unit, confidence)


@plugins.register_area("aip", "confident_aip", ConfidentAIP,
                      settings=ConfidentSettings)
def make_confident_aip(settings, **kwargs):
    return ConfidentAIP(min_confidence=settings.min_confidence, **kwargs)
