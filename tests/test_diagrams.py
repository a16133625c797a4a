"""The block diagrams checked in beside the scenarios are up to date."""

import unittest

from mns_drake.diagram.build import PHASES
from mns_drake.diagram.drawings import (
    PICTURES,
    SCENARIOS,
    canonical_dot,
    render_diagrams,
)


class TestCheckedInDiagrams(unittest.TestCase):
    def test_every_scenario_has_its_current_diagrams(self):
        for path in SCENARIOS.glob("*.yaml"):
            for phase in PHASES:
                self.assertTrue((PICTURES / f"{path.stem}.{phase}.dot")
                                .is_file(), (path.name, phase))
        stale = render_diagrams(check=True)
        self.assertEqual(stale, [], "run `mns-drake diagrams`")

    def test_canonical_dot_ignores_system_numbers_and_edge_order(self):
        a = "digraph _17 {\ns17 [x];\ns4 -> s17;\ns17 -> s4;\n}\n"
        b = "digraph _90 {\ns90 [x];\ns90 -> s3;\ns3 -> s90;\n}\n"
        self.assertEqual(canonical_dot(a), canonical_dot(b))
        self.assertNotEqual(canonical_dot(a), canonical_dot(
            "digraph _17 {\ns17 [y];\ns4 -> s17;\ns17 -> s4;\n}\n"))


if __name__ == "__main__":
    unittest.main()
