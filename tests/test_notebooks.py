"""The notebooks run from top to bottom (a failing cell fails the suite),
and are what notebooks/make_notebooks.py writes."""

import concurrent.futures
import importlib.util
import pathlib
import unittest

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


class TestNotebooks(unittest.TestCase):
    def test_there_are_five(self):
        self.assertEqual(len(NOTEBOOKS), 5)

    def test_checked_in_notebooks_match_their_source(self):
        spec = importlib.util.spec_from_file_location(
            "make_notebooks", ROOT / "notebooks" / "make_notebooks.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        texts = module.notebook_texts()
        self.assertEqual(sorted(texts), [p.name for p in NOTEBOOKS])
        for path in NOTEBOOKS:
            self.assertEqual(path.read_text(), texts[path.name],
                             f"{path.name}: run notebooks/make_notebooks.py")

    def test_every_cell_runs(self):
        # Two at a time, one a core (each runs its scenario in one
        # process, as experiment.run does by default).
        with concurrent.futures.ThreadPoolExecutor(2) as pool:
            runs = {path: pool.submit(execute, path) for path in NOTEBOOKS}
        for path, run in runs.items():
            with self.subTest(notebook=path.name):
                run.result()


def execute(path):
    """Runs every cell of the notebook at ``path`` (raises on a failing
    one)."""
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=900, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()


if __name__ == "__main__":
    unittest.main()
