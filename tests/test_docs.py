"""Every document the code, tests, benchmarks and docs cite is in the
repository, and every link between the docs resolves."""

import pathlib
import re
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = [*ROOT.glob("mns_drake/**/*.py"), *ROOT.glob("tests/*.py"),
           *ROOT.glob("bench/*.py"), *ROOT.glob("scripts/*"),
           ROOT / "README.md", *ROOT.glob("docs/*.md"),
           *ROOT.glob("diagrams/*.yaml")]
SOURCES.remove(pathlib.Path(__file__).resolve())
# A Markdown file named in text: docs/x.md, x.md, or a link (x.md#part).
CITED = re.compile(r"(?<![\w/.-])((?:docs/)?[A-Za-z0-9_]+\.md)\b")
# Files a run writes, not documents.
WRITTEN = {"report.md", "view_tuning.md", "sweep.md"}


class TestCitedDocuments(unittest.TestCase):
    def test_every_cited_document_exists(self):
        missing = []
        for source in SOURCES:
            text = source.read_text()
            for name in set(CITED.findall(text)) - WRITTEN:
                here = source.parent / name
                if not ((ROOT / name).is_file() or here.is_file()
                        or (ROOT / "docs" / name).is_file()):
                    missing.append(f"{source.relative_to(ROOT)}: {name}")
        self.assertEqual(missing, [])

    def test_nothing_cites_an_issue_note(self):
        # Issue threads are not in a clone: what the code relies on is in
        # docs/.
        for source in SOURCES:
            self.assertNotIn("issue note", source.read_text(), source)

    def test_the_readme_is_a_guide_of_at_most_300_lines(self):
        # The measurements live in docs/results.md.
        readme = (ROOT / "README.md").read_text()
        self.assertLessEqual(len(readme.splitlines()), 300)
        self.assertIn("docs/results.md", readme)

    def test_the_docs_index_lists_every_page(self):
        index = (ROOT / "docs" / "README.md").read_text()
        for page in ROOT.glob("docs/*.md"):
            if page.name != "README.md":
                self.assertIn(f"({page.name})", index, page.name)


if __name__ == "__main__":
    unittest.main()
