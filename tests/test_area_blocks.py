"""Bring your own block, beyond STSp's features: F5's motor model,
PF's and STSa's memory and whole areas, registered from modules outside
the package, held to their contracts before anything is simulated."""

import json
import pathlib
import textwrap
import unittest

import numpy as np
from test_blocks import PluginFolder, cli

from mns_drake import plugins
from mns_drake.areas.aip import AIP
from mns_drake.areas.behaviours import Behaviours
from mns_drake.areas.f5 import F5
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.stsp import STSp
from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.diagram.phase_types import untrained
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.pipeline.preflight import preflight
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.scenario import load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
TINY = str(ROOT / "tests" / "sweeps" / "tiny.yaml")
MOTOR = ROOT / "examples" / "template_motor_model.py"
AIP_BLOCK = ROOT / "examples" / "confident_aip.py"
SHIPPED = {"stsp": STSp, "f5": F5, "pf": PF, "stsa": STSa, "aip": AIP,
           "behaviours": Behaviours}
# TINY with a recall of behaviours, so that every area is built.
WAVE = ("repertoire: {behaviours: {wave: {primitives: [RAR90, RAL90, "
        "RAR90, RAL90]}}}, recall: {behaviours: {names: [wave]}}")


def untrained_diagram(scenario, phase):
    return BuildMnsDiagram(scenario=scenario, phase=phase,
                           learned=untrained(scenario),
                           schedule=phase_schedule(scenario, phase))


class TestShippedAreasMeetTheirContracts(unittest.TestCase):
    def test_every_area_in_every_phase(self):
        # The shipped classes registered as blocks go through the same
        # check a researcher's block does, in each phase's diagram.
        for area, cls in SHIPPED.items():
            plugins.register_area(area, f"shipped_{area}", cls)(
                lambda settings, cls=cls, **kwargs: cls(**kwargs))
        chosen = ", ".join(f"{a}: {{name: shipped_{a}}}" for a in SHIPPED)
        scenario = load_scenario([TINY], overrides=f"{{{WAVE}, area_blocks: "
                                 f"{{{chosen}}}}}")
        preflight(scenario)
        mns = untrained_diagram(scenario, "recall")
        self.assertIsInstance(mns.behaviours, Behaviours)

    def test_a_changed_contract_is_noticed(self):
        from mns_drake.areas.contracts import AreaContract, Port, check_area
        aip = AIP(streams=["v0"], period=0.1, learning=True)
        ok = AreaContract("aip", (Port("unit_v0", 6, ""),),
                          (Port("recall_v0", 6, ""),), ("memory",), True,
                          0.1)
        check_area("shipped", aip, ok)
        for change, needle in (
                ({"inputs": (Port("unit_v9", 4, "x"),)}, "'unit_v9'"),
                ({"outputs": (Port("recall_v0", 7, ""),)}, "size 6, not "
                 "size 7"),
                ({"methods": ("forget",)}, "method forget"),
                ({"period": 0.05}, "made 2 state updates")):
            with self.subTest(needle):
                fields = {**ok.__dict__, **change}
                with self.assertRaisesRegex(plugins.BlockError, needle):
                    check_area("shipped", aip, AreaContract(**fields))


class TestMotorModel(PluginFolder):
    CHOOSE = '{f5: {model: !Plugin {name: %s, settings: "%s"}}}'

    def test_a_plugin_motor_model_learns_and_is_saved(self):
        out = self.dir / "out"
        result = cli("run", TINY, "--plugin", str(MOTOR), "--set",
                     self.CHOOSE % ("template_hmm", "{n_states: 5}"),
                     "--out", str(out), "--quiet")
        self.assertEqual(result.returncode, 0, result.stderr)
        report = json.loads((out / "report.json").read_text())
        # Two actions, two classes of 5 states each.
        self.assertEqual(report["f5"]["motor_classes"], 2)
        self.assertEqual(report["f5"]["nodes"], 10)
        self.assertLess(report["f5"]["regeneration_rms_rad"]["max"], 0.05)
        metadata = json.loads(np.load(out / "model.npz")["metadata"]
                              .tobytes())
        self.assertIn("TemplateHMM", json.dumps(metadata["learned"]))
        again = cli("recall", "--model", str(out / "model.npz"),
                    "--plugin", str(MOTOR), "--out", str(self.dir / "r"),
                    "--quiet")
        self.assertEqual(again.returncode, 0, again.stderr)

    def test_contract_breaks_are_refused(self):
        base = MOTOR.read_text().split("@plugins.register_motor_model")[0]
        register = textwrap.dedent('''
            @plugins.register_motor_model("broken", {cls})
            def make(settings, **kwargs):
                return {cls}(**kwargs)
            ''')
        cases = {
            "no partial_fit": ('''
                class Lazy:
                    def __init__(self, **kwargs): pass
                    def resonance(self, O, partial=False): return 0.0
                    def generate(self, n): return None
                ''', "Lazy", "lacks partial_fit"),
            "resonance out of range": ('''
                class Loud(TemplateHMM):
                    def resonance(self, O, partial=False): return 3.0
                ''', "Loud", "resonance gave 3.0"),
            "generate of the wrong shape": ('''
                class Short(TemplateHMM):
                    def generate(self, n):
                        return super().generate(n)[:, :2]
                ''', "Short", "generate(7) gave shape (7, 2), not (7, 6)"),
        }
        for what, (text, cls, needle) in cases.items():
            with self.subTest(what):
                plugin = self.module(base + textwrap.dedent(text)
                                     + register.format(cls=cls))
                out = self.dir / "out"
                self.refused(cli("run", TINY, "--plugin", plugin, "--set",
                                 self.CHOOSE % ("broken", ""), "--out",
                                 str(out)),
                             "motor model 'broken'", needle)
                self.assertFalse(out.exists())
        self.refused(cli("run", TINY, "--plugin", str(MOTOR), "--set",
                         self.CHOOSE % ("template", ""), "--out",
                         str(self.dir / "o")),
                     "f5.model.name", "known: template_hmm")


MEMORY = textwrap.dedent('''
    import numpy as np
    from mns_drake import plugins
    from mns_drake.learning.tgar_am import TGARAM

    class Remembering(TGARAM):
        """The paper's memory, counting what it memorizes."""
        def memorize(self, V, label):
            self.memorized_ = getattr(self, "memorized_", 0) + 1
            super().memorize(V, label)
    ''')


class TestMemory(PluginFolder):
    CHOOSE = '{pf: {memory: !Plugin {name: %s}}, stsa: {memory: !Plugin ' \
        '{name: %s}}}'

    def register(self, cls, name="remembering"):
        return textwrap.dedent(f'''
            @plugins.register_memory("{name}", {cls})
            def make(settings, **kwargs):
                return {cls}(**kwargs)
            ''')

    def test_a_plugin_memory_is_what_pf_and_stsa_hold(self):
        plugin = self.module(MEMORY + self.register("Remembering"))
        plugins.load_plugins([plugin])
        scenario = load_scenario([TINY], overrides=self.CHOOSE % (
            "remembering", "remembering"))
        mns = untrained_diagram(scenario, "association")
        context = mns.diagram.CreateDefaultContext()
        for area in (mns.pf, mns.stsa):
            memory = area.state(area.GetMyContextFromRoot(context)).memory
            self.assertEqual(type(memory).__name__, "Remembering")
            self.assertIsInstance(memory, TGARAM)
            self.assertEqual(memory.vigilance, getattr(
                scenario, area.get_name()).vigilance)

    def test_the_whole_run_memorizes_through_it(self):
        plugin = self.module(MEMORY + self.register("Remembering"))
        out = self.dir / "out"
        result = cli("run", TINY, "--plugin", plugin, "--set",
                     self.CHOOSE % ("remembering", "remembering"), "--out",
                     str(out), "--quiet")
        self.assertEqual(result.returncode, 0, result.stderr)
        learned = json.dumps(json.loads(np.load(out / "model.npz")[
            "metadata"].tobytes())["learned"])
        self.assertIn("Remembering", learned)
        self.assertIn("memorized_", learned)

    def test_contract_breaks_are_refused(self):
        cases = {
            "no recall_hetero": ('''
                class Forgetful(Remembering):
                    recall_hetero = None
                ''', "Forgetful", "lacks recall_hetero"),
            "recall_auto of a label never given": ('''
                class Confused(Remembering):
                    def recall_auto(self, V, labels=None, partial=False,
                                    **tests):
                        return "elsewhere", 1.0
                ''', "Confused", "recall_auto gave ('elsewhere', 1.0)"),
            "recall_auto without the recall tests": ('''
                class Untested(Remembering):
                    def recall_auto(self, V, labels=None, partial=False):
                        return super().recall_auto(V, labels=labels,
                                                   partial=partial)
                ''', "Untested", "unexpected keyword argument "
                "'end_vigilance'"),
        }
        for what, (text, cls, needle) in cases.items():
            with self.subTest(what):
                plugin = self.module(MEMORY + textwrap.dedent(text)
                                     + self.register(cls, "broken"))
                self.refused(cli("run", TINY, "--plugin", plugin, "--set",
                                 '{pf: {memory: !Plugin {name: broken}}}',
                                 "--out", str(self.dir / "out")),
                             "memory block 'broken'", needle)


class TestWholeArea(PluginFolder):
    CHOOSE = '{area_blocks: {aip: {name: %s, settings: "%s"}}}'

    def test_a_plugin_area_is_in_the_diagram_and_the_report(self):
        plugins.load_plugins([str(AIP_BLOCK)])
        scenario = load_scenario([TINY], overrides=self.CHOOSE % (
            "confident_aip", "{min_confidence: 0.5}"))
        mns = untrained_diagram(scenario, "recall")
        self.assertEqual(type(mns.aip).__name__, "ConfidentAIP")
        self.assertEqual(mns.aip.min_confidence, 0.5)
        self.assertIs(mns.diagram.GetSubsystemByName("brain")
                      .GetSubsystemByName("aip"), mns.aip)
        # Above any resonance, every recall of AIP fails, in its signals
        # and in the report.
        reports = {}
        # Each visual class of the tiny scenario is one sequence: the
        # trained camera's stricter recall tests fail its v1 (1 of 2
        # recalled at the memory's vigilance, 0 with them), so they are
        # laid off here to leave AIP something to refuse.
        before = str(ROOT / "scenarios" / "ablation_recall_tests.yaml")
        for floor in (0.0, 1.0):
            out = self.dir / f"out{floor}"
            result = cli("run", TINY, before, "--plugin", str(AIP_BLOCK),
                         "--set",
                         self.CHOOSE % ("confident_aip",
                                        f"{{min_confidence: {floor}}}"),
                         "--out", str(out), "--quiet")
            self.assertEqual(result.returncode, 0, result.stderr)
            reports[floor] = json.loads((out / "report.json").read_text())
            with np.load(out / "signals.npz") as signals:
                final = signals["recall/aip.recall_v1/x"][-1]
            self.assertGreater(final[0], 0)
            if floor == 1.0:
                self.assertEqual((final[1], final[3]), (-1.0, 1.0))
        v1 = {f: r["recall"]["per_view"]["v1"] for f, r in reports.items()}
        self.assertGreater(v1[0.0]["correct"], 0)
        self.assertEqual(v1[1.0]["correct"], 0)
        self.assertEqual(v1[1.0]["failed"], v1[1.0]["trials"])

    def test_contract_breaks_are_refused(self):
        head = AIP_BLOCK.read_text().split("@plugins.register_area")[0]
        register = textwrap.dedent('''
            @plugins.register_area("aip", "broken", {cls})
            def make(settings, **kwargs):
                return {cls}(**kwargs)
            ''')
        cases = {
            "a missing port": ('''
                from pydrake.systems.framework import LeafSystem
                class Mute(LeafSystem):
                    def __init__(self, streams, period, learning, memory):
                        super().__init__()
                ''', "Mute", "lacks the input port 'unit_v0'"),
            "a port of the wrong size": ('''
                class Wide(AIP):
                    def __init__(self, **kwargs):
                        super().__init__(**kwargs)
                        self.DeclareVectorOutputPort(
                            "recall_extra", 2, lambda c, o: None)
                    def DeclareVectorOutputPort(self, name, size, *a, **k):
                        return super().DeclareVectorOutputPort(
                            name, size + 1 if name == "recall_v0" else
                            size, *a, **k)
                ''', "Wide", "output port 'recall_v0' has size 7, not "
                "size 6"),
            "a missing method": ('''
                class Amnesic(AIP):
                    memory = None
                ''', "Amnesic", "lacks the method memory"),
            "the wrong update period": ('''
                class Slow(AIP):
                    def DeclarePeriodicUnrestrictedUpdateEvent(
                            self, period, offset, update):
                        super().DeclarePeriodicUnrestrictedUpdateEvent(
                            2 * period, offset, update)
                ''', "Slow", "made 2 state updates in its first 3 periods"),
        }
        for what, (text, cls, needle) in cases.items():
            with self.subTest(what):
                plugin = self.module(head + textwrap.dedent(text)
                                     + register.format(cls=cls))
                out = self.dir / "out"
                self.refused(cli("run", TINY, "--plugin", plugin, "--set",
                                 self.CHOOSE % ("broken", ""), "--out",
                                 str(out)),
                             "aip area block 'broken'", needle)
                self.assertFalse(out.exists())
        self.refused(cli("run", TINY, "--set",
                         '{area_blocks: {pfc: {name: x}}}', "--out",
                         str(self.dir / "o")), "area_blocks", "'pfc'",
                     "stsp, f5, pf, stsa, aip")


if __name__ == "__main__":
    unittest.main()
