"""The package's layout: no module imports itself round a circle, and no
function does more than one job (none over 80 lines)."""

import ast
import pathlib
import unittest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "mns_drake"


def module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: pathlib.Path, modules: set) -> set:
    """The package's modules ``path`` imports anywhere in it (in a function
    too: an import deferred to run time still runs in a circle)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) -
                                        node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    return {m for m in found if m in modules and m != name}


def import_graph() -> dict:
    paths = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: imports(p, set(paths)) for m, p in paths.items()}


def circles(graph: dict) -> list:
    """The strongly connected components of more than one module
    (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, edges = work[-1]
            nxt = next(edges, None)
            if nxt is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif nxt not in index:
                index[nxt] = low[nxt] = len(index)
                stack.append(nxt)
                on_stack.add(nxt)
                work.append((nxt, iter(sorted(graph[nxt]))))
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
    return found


class TestImports(unittest.TestCase):
    def test_no_import_circle(self):
        self.assertEqual(circles(import_graph()), [])

    def test_a_circle_is_found(self):
        graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
        self.assertEqual(circles(graph), [["a", "b", "c"]])
        self.assertEqual(circles({"a": {"b"}, "b": set()}), [])

    def test_the_graph_sees_deferred_and_relative_imports(self):
        graph = import_graph()
        # shards imports the Dask cluster inside a function.
        self.assertIn("mns_drake.distributed.cluster",
                      graph["mns_drake.distributed.shards"])
        self.assertIn("mns_drake.scenario.loading",
                      graph["mns_drake.scenario"])


# One job a function: no longer than this many lines (docstring in).
MAX_FUNCTION_LINES = 80


def long_functions(max_lines: int = MAX_FUNCTION_LINES) -> list:
    """"module.py:function (lines)" of every function of the package
    longer than ``max_lines``."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > max_lines:
                    found.append(f"{path.relative_to(PACKAGE)}:{node.name} "
                                 f"({lines})")
    return found


class TestFunctions(unittest.TestCase):
    def test_no_function_is_over_80_lines(self):
        self.assertEqual(long_functions(), [])

    def test_the_count_sees_a_long_function(self):
        # A bar of 20 lines finds the package's longer functions.
        self.assertTrue(long_functions(20))


if __name__ == "__main__":
    unittest.main()
