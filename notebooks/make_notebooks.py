"""Writes the notebooks of this folder (run it after editing a cell here).

The notebooks are kept as code here so that a change to them is a reviewable
diff; the .ipynb files are what a researcher opens (and what the test suite
executes, tests/test_notebooks.py).
"""

import pathlib

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = pathlib.Path(__file__).resolve().parent

# Two pairs, each babbled twice: from one babble PF's path test
# (pf.path_vigilance) fails two of the four primitives (docs/scenario.md).
SMALL = ('"{babbling: {actions: [RAR90, BAR180], repetitions: 2}, '
         'recall: {salt_pepper: [0.0, 0.2]}}"')

NOTEBOOKS = {
    "01_whole_experiment.ipynb": [
        new_markdown_cell(
            "# The whole experiment, step by step\n\n"
            "Babbling before the mirror (STSp and F5 learn), the association "
            "pass (PF and STSa memorise what each view sees with F5's motor "
            "class), then recall: a partner performs the primitives and the "
            "observer recognises and imitates them. This runs "
            "`scenarios/quick.yaml` cut down to two raise-lower pairs, as "
            "`mns-drake run` would."),
        new_code_cell(
            "import json, pathlib, tempfile\n"
            "from IPython.display import Image, Markdown, display\n"
            "from mns_drake.pipeline import experiment\n"
            "from mns_drake.scenario import load_scenario\n\n"
            "scenario = load_scenario(['scenarios/quick.yaml'], overrides="
            f"{SMALL})\n"
            "out = pathlib.Path(tempfile.mkdtemp()) / 'run'\n"
            "report = experiment.run(scenario=scenario, out_dir=out)\n"
            "report['timing']"),
        new_markdown_cell("## Segmentation (Table 1) and F5"),
        new_code_cell(
            "seg = report['segmentation']['per_view']\n"
            "assert seg['v0']['boundary_f1'] > 0.9\n"
            "display(Markdown((out / 'report.md').read_text()"
            ".split('## F5')[0]))\n"
            "display(Image(str(out / 'figures' / 'significance_v0.png')))"),
        new_code_cell(
            "f5 = report['f5']\n"
            "print(f5['motor_classes'], 'motor classes,', f5['nodes'], "
            "'nodes, purity', f5['class_purity'])\n"
            "display(Image(str(out / 'figures' / 'f5_vigilance.png')))\n"
            "display(Image(str(out / 'figures' / 'f5_generated.png')))"),
        new_markdown_cell("## Recall (Table 2), noise, early recognition, "
                          "imitation"),
        new_code_cell(
            "for view, row in report['recall']['per_view'].items():\n"
            "    print(view, row)\n"
            "assert report['recall']['per_view']['v0']['recall_rate_pct'] "
            "== 100.0\n"
            "print('imitation RMS', report['imitation']['joint_rmse_rad'])\n"
            "display(Image(str(out / 'figures' / 'recall_noise.png')))\n"
            "display(Image(str(out / 'figures' / 'early_recognition.png')))"),
        new_markdown_cell(
            "The replays `recording.html` and `recording_recall.html` open "
            "in a browser; the grey/green sphere over the demonstrator is "
            "STSp's segment state, the cube the recalled class."),
    ],
    "02_inspect_an_area.ipynb": [
        new_markdown_cell(
            "# Inspecting one area: STSp and F5 during babbling\n\n"
            "Build the babbling diagram yourself, simulate it, then read "
            "the areas' logged ports and their learned state from the "
            "context."),
        new_code_cell(
            "import matplotlib.pyplot as plt\n"
            "import numpy as np\n"
            "from mns_drake.diagram.build import BuildMnsDiagram\n"
            "from mns_drake.pipeline.simulation import phase_schedule, simulate\n"
            "from mns_drake.scenario import load_scenario\n\n"
            "scenario = load_scenario(['scenarios/quick.yaml'], overrides="
            "\"{babbling: {actions: [RAR90], repetitions: 2}, "
            "perspectives: []}\")\n"
            "mns = BuildMnsDiagram(scenario=scenario, schedule=phase_schedule("
            "scenario, 'babbling'))\n"
            "context, _ = simulate(mns)\n"
            "sorted(mns.loggers)"),
        new_code_cell(
            "t, zeta = mns.log(context, 'stsp_v0.significance_ratio')\n"
            "_, state = mns.log(context, 'stsp_v0.segment_state')\n"
            "_, nodes = mns.log(context, 'f5.node_count')\n"
            "fig, axes = plt.subplots(3, 1, figsize=(10, 6), sharex=True)\n"
            "axes[0].semilogy(t, np.maximum(zeta[:, 0], 1e-6)); "
            "axes[0].set_ylabel('zeta')\n"
            "axes[1].plot(t, state); axes[1].set_ylabel('segment state')\n"
            "axes[2].plot(t, nodes); axes[2].set_ylabel('F5 nodes')\n"
            "axes[2].set_xlabel('time (s)');"),
        new_code_cell(
            "stsp = mns.stsp['v0']\n"
            "channel = stsp.channel(stsp.GetMyContextFromRoot(context))\n"
            "print('primitives found:', channel.segmenter_.segments_)\n"
            "print('kernel dictionary:', len(channel.model.dictionary_), "
            "'frames')\n"
            "f5 = mns.f5.state(mns.f5.GetMyContextFromRoot(context))\n"
            "print('F5 learned (first, last, class):', f5.learned)\n"
            "assert len(channel.segmenter_.segments_) == 4\n"
            "assert len(f5.repertoire.classes_) == 2"),
        new_markdown_cell(
            "After any `mns-drake run`, the same signals are in "
            "`RUN_DIR/signals.npz`: `mns-drake plot RUN_DIR "
            "stsp_v0.significance_ratio f5.node_count` draws them with the "
            "true primitives shaded."),
    ],
    "03_ablation.ipynb": [
        new_markdown_cell(
            "# Writing and running an ablation\n\n"
            "An ablation is a scenario file that swaps one block: here "
            "STSp's Inc-KSFA is replaced by incremental PCA. No code "
            "changes: `build.py` reads the block's name from the scenario."),
        new_code_cell(
            "import pathlib, tempfile\n"
            "from IPython.display import Markdown\n"
            "from mns_drake.pipeline import experiment\n"
            "from mns_drake.outputs.compare import compare_runs\n"
            "from mns_drake.scenario import load_scenario\n\n"
            "folder = pathlib.Path(tempfile.mkdtemp())\n"
            "ablation = folder / 'my_ablation.yaml'\n"
            "ablation.write_text('stsp:\\n  features: !Pca {}\\n')\n"
            f"small = {SMALL}\n"
            "runs = {}\n"
            "for name, files in (('full', ['scenarios/quick.yaml']),\n"
            "                    ('pca', ['scenarios/quick.yaml', ablation])):\n"
            "    scenario = load_scenario(files, overrides=small)\n"
            "    runs[name] = folder / name\n"
            "    experiment.run(scenario=scenario, out_dir=runs[name])\n"
            "Markdown(compare_runs(runs.values()))"),
        new_markdown_cell(
            "The same from a shell: `mns-drake run scenarios/quick.yaml "
            "scenarios/ablation_pca.yaml --out pca`, then `mns-drake compare "
            "full pca`."),
    ],
    "04_your_own_block.ipynb": [
        new_markdown_cell(
            "# Your own block in the full diagram\n\n"
            "A feature block for STSp written here, in a few lines: random "
            "projections of the frame, squashed by tanh, then the "
            "package's incremental linear SFA on them. Registered under a "
            "name, a scenario chooses it with `!Plugin`; the contract "
            "(`mns_drake/plugins/registry.py`, `FeatureModel`) is checked before "
            "anything runs."),
        new_code_cell(
            "import dataclasses\n"
            "import numpy as np\n"
            "from mns_drake import plugins\n"
            "from mns_drake.learning.inc_ksfa import IncrementalLinearSFA\n\n"
            "@dataclasses.dataclass\n"
            "class Settings:\n"
            "    n_projections: int = 48\n\n"
            "class RandomTanhSFA(IncrementalLinearSFA):\n"
            "    def __init__(self, *, n_projections=48, n_components=8,\n"
            "                 whiten_tol=1e-3, max_rank=None):\n"
            "        super().__init__(n_components=n_components,\n"
            "                         whiten_tol=whiten_tol, max_rank=max_rank)\n"
            "        self.n_projections = n_projections\n\n"
            "    def _expand(self, X):\n"
            "        if not hasattr(self, 'projection_'):\n"
            "            rng = np.random.default_rng(0)\n"
            "            self.projection_ = rng.normal(\n"
            "                0, X.shape[1] ** -0.5, (X.shape[1], self.n_projections))\n"
            "        return np.tanh(X @ self.projection_)\n\n"
            "@plugins.register_features('random_tanh', RandomTanhSFA,\n"
            "                          settings=Settings)\n"
            "def make(settings, *, n_components, whiten_tol):\n"
            "    return RandomTanhSFA(n_projections=settings.n_projections,\n"
            "                         n_components=n_components,\n"
            "                         whiten_tol=whiten_tol)"),
        new_markdown_cell(
            "A motor model for F5, in a few lines too: a chain of "
            "`n_states` states laid evenly along each segment (frame t of "
            "T in state floor(t n / T)), each state the mean and spread of "
            "its frames. Subclassing `LeftToRightHMM` gives resonance "
            "(Eq 15), decoding and playback; the contract is "
            "`plugins.MotorModel`."),
        new_code_cell(
            "from mns_drake.learning.gaussians import GaussianNodes\n"
            "from mns_drake.learning.hmm import LeftToRightHMM\n\n"
            "class EvenChain(LeftToRightHMM):\n"
            "    def __init__(self, *, n_states=6, vigilance=0.85,\n"
            "                 initial_covariance=0.3, covariance_floor=0.01):\n"
            "        self.n_states, self.vigilance = n_states, vigilance\n"
            "        self.initial_covariance = initial_covariance\n"
            "        self.covariance_floor = covariance_floor\n\n"
            "    gaussians = property(lambda self: self.nodes_)\n\n"
            "    def partial_fit(self, O):\n"
            "        k, (T, dim) = self.n_states, O.shape\n"
            "        if not self._fitted():\n"
            "            self.nodes_ = GaussianNodes(dim, self.initial_covariance)\n"
            "            self.frames_ = [[] for _ in range(k)]\n"
            "            self.n_sequences_ = self.n_samples_seen_ = 0\n"
            "            self.distance_sum_ = 0.0\n"
            "        phase = np.minimum(np.arange(T) * k // T, k - 1)\n"
            "        for j in range(k):\n"
            "            self.frames_[j].extend(O[phase == j])\n"
            "        means = np.array([np.mean(f, axis=0) for f in self.frames_])\n"
            "        spread = [np.diag(np.maximum(np.var(f, axis=0),\n"
            "                                     self.covariance_floor))\n"
            "                  for f in self.frames_]\n"
            "        self.nodes_.set(means, spread)\n"
            "        self.n_sequences_ += 1\n"
            "        self.n_samples_seen_ += T\n"
            "        self.distance_sum_ += np.linalg.norm(O - means[phase], axis=1).sum()\n"
            "        self._phase_count = np.array([len(f) for f in self.frames_])\n"
            "        leave = np.minimum(1.0, k * self.n_sequences_ / self.n_samples_seen_)\n"
            "        self.transmat_ = np.diag(np.r_[np.full(k - 1, 1 - leave), 1.0])\n"
            "        self.transmat_ += np.diag(np.full(k - 1, leave), 1)\n"
            "        self.startprob_, self.endprob_ = np.eye(k)[0], np.eye(k)[-1]\n"
            "        self.start_counts_ = self.n_sequences_ * self.startprob_\n"
            "        self.end_counts_ = self.n_sequences_ * self.endprob_\n"
            "        return self\n\n"
            "@plugins.register_motor_model('even_chain', EvenChain)\n"
            "def make_chain(settings, **tgarm):\n"
            "    return EvenChain(**tgarm)"),
        new_code_cell(
            "import pathlib, tempfile\n"
            "from IPython.display import Markdown\n"
            "from mns_drake.pipeline import experiment\n"
            "from mns_drake.outputs.compare import compare_runs\n"
            "from mns_drake.scenario import load_scenario\n\n"
            "folder = pathlib.Path(tempfile.mkdtemp())\n"
            "blocks_tried = {\n"
            "    'paper': '{}',\n"
            "    'random_tanh': ('{stsp: {features: !Plugin {name: random_tanh, '\n"
            "                    'settings: \"{n_projections: 48}\"}}}'),\n"
            "    'even_chain': '{f5: {model: !Plugin {name: even_chain}}}'}\n"
            f"small = {SMALL}\n"
            "runs = {}\n"
            "for name, overlay in blocks_tried.items():\n"
            "    scenario = load_scenario(['scenarios/quick.yaml'],\n"
            "                             overrides=small,\n"
            "                             extra=[('this cell', overlay)])\n"
            "    runs[name] = folder / name\n"
            "    experiment.run(scenario=scenario, out_dir=runs[name])\n"
            "Markdown(compare_runs(runs.values()))"),
        new_markdown_cell(
            "From a shell, the same block in a file of your own: "
            "`mns-drake run scenarios/quick.yaml --plugin my_block.py --set "
            "'{stsp: {features: !Plugin {name: random_tanh}}}'` "
            "(`examples/` has such files: a feature block, a motor model "
            "and a whole AIP). A block that breaks its contract is refused "
            "with one line naming it and what is wrong."),
    ],
    "05_your_own_repertoire.ipynb": [
        new_markdown_cell(
            "# Your own primitive and behaviour\n\n"
            "The repertoire is data (docs/design.md, \"The repertoire\" and "
            "\"Behaviours\"): a pose names the joints it changes (ROBOTIS "
            "names, radians; the rest stay at rest), a primitive moves from "
            "one pose to another, a behaviour is a chain of primitives from "
            "rest back to rest. Here: both arms raised to 135 degrees "
            "sideways and lowered, a behaviour of it alone and one that "
            "begins with Table 1's right arm forward. The observer babbles "
            "the new primitives with two of Table 1's; in the recall the "
            "partner shows each behaviour once, naming it, then performs "
            "each again beside a chain that is no behaviour."),
        new_code_cell(
            "import pathlib, tempfile\n"
            "from IPython.display import Markdown\n"
            "from mns_drake.pipeline import experiment\n"
            "from mns_drake.scenario import load_scenario\n\n"
            "mine = '''\n"
            "repertoire:\n"
            "  poses:\n"
            "    both_sideways135: {r_shoulder_roll: 1.5, "
            "l_shoulder_roll: -1.5}\n"
            "  primitives:\n"
            "    BAR135: {description: Both Arms Raise 135deg, start: rest,\n"
            "             end: both_sideways135}\n"
            "    BAL135: {description: Both Arms Lower 135deg,\n"
            "             start: both_sideways135, end: rest}\n"
            "  behaviours:\n"
            "    jumping_jack: {description: Both arms up sideways twice,\n"
            "                   primitives: [BAR135, BAL135, BAR135, "
            "BAL135]}\n"
            "    salute_jack: {description: The right arm forward then both "
            "sideways,\n"
            "                  primitives: [RRAF90, LRAF90, BAR135, "
            "BAL135]}\n"
            "babbling: {actions: [BAR135, RRAF90, RAR90], repetitions: 2}\n"
            "recall:\n"
            "  salt_pepper: [0.0]\n"
            "  behaviours: {names: [jumping_jack, salute_jack], watched: 1,\n"
            "               repetitions: 1, unknown_chains: 1}\n"
            "'''\n"
            "scenario = load_scenario(['scenarios/quick.yaml'],\n"
            "                         extra=[('this cell', mine)])\n"
            "out = pathlib.Path(tempfile.mkdtemp()) / 'run'\n"
            "report = experiment.run(scenario=scenario, out_dir=out)\n"
            "per_action = report['segmentation']['per_action']\n"
            "{label: per_action[label] for label in ('BAR135', 'BAL135')}"),
        new_markdown_cell(
            "F5 learned the new primitives as motor classes of their own, "
            "and the behaviour level (`areas/behaviours.py`) learned each "
            "behaviour from what each view recalled of its one showing. "
            "The behaviours table, view by view:"),
        new_code_cell(
            "behaviours = report['behaviours']\n"
            "assert behaviours['learned'] == ['jumping_jack', 'salute_jack']\n"
            "rows = behaviours['per_view'].values()\n"
            "assert all(row['wrong'] == 0 for row in rows)\n"
            "assert max(row['correct'] for row in rows) == 2\n"
            "Markdown('## Behaviours' + (out / 'report.md').read_text()\n"
            "         .split('## Behaviours')[1].split('\\n## ')[0])"),
        new_markdown_cell(
            "`recording_recall.html` in the run's folder replays the recall "
            "in a browser; the plate under the legend names the behaviour "
            "of the self view's last chain. From a shell: put the YAML in a "
            "file and `mns-drake run scenarios/quick.yaml mine.yaml`."),
    ],
}


def notebook_texts() -> dict:
    """File name -> the notebook's JSON text (cell ids numbered, so the
    text is the same every time)."""
    texts = {}
    for name, cells in NOTEBOOKS.items():
        for i, cell in enumerate(cells):
            cell["id"] = f"cell-{i}"
        notebook = new_notebook(cells=cells, metadata={"kernelspec": {
            "name": "python3", "display_name": "Python 3",
            "language": "python"}})
        texts[name] = nbformat.writes(notebook) + "\n"
    return texts


if __name__ == "__main__":
    for name, text in notebook_texts().items():
        (HERE / name).write_text(text)
