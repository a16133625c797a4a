"""``mns-drake compare DIR ...``: the headline numbers side by side (a
Markdown table), e.g. the full model against its ablations. A run folder
is a column; a sweep folder (``sweep.json``) is a column per variant, each
cell the mean over seeds with its 95 % interval."""

from __future__ import annotations

import json
import pathlib

from mns_drake.outputs.headline import headline_numbers
from mns_drake.sweeps.aggregate import summary_cell


def _read_json(path: pathlib.Path, what: str) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"'{path.parent}' is not a {what} folder "
                                f"(no {path.name})")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"'{path}' is not readable ({type(e).__name__}: "
                         f"{e})") from None


def _run_column(folder: pathlib.Path) -> dict:
    report = _read_json(folder / "report.json", "run")
    try:
        return {name: format(value, fmt) for name, (value, fmt)
                in headline_numbers(report).items()}
    except (KeyError, TypeError) as e:
        raise ValueError(f"'{folder / 'report.json'}' is not a readable "
                         f"report ({type(e).__name__}: {e})") from None


def _sweep_columns(folder: pathlib.Path) -> dict:
    sweep = _read_json(folder / "sweep.json", "sweep")
    columns = {}
    for name, variant in sweep["variants"].items():
        columns[f"{folder}: {name}"] = {
            row: summary_cell(s) for row, s in variant["numbers"].items()}
    return columns


def compare_runs(folders) -> str:
    """The Markdown table of the folders' headline numbers. Raises
    FileNotFoundError / ValueError naming a folder that is neither a run
    nor a sweep, or whose report cannot be read."""
    columns = {}
    for folder in map(pathlib.Path, folders):
        if (folder / "sweep.json").is_file():
            columns.update(_sweep_columns(folder))
        else:
            columns[str(folder)] = _run_column(folder)
    names = []
    for rows in columns.values():
        names += [n for n in rows if n not in names]
    lines = ["| | " + " | ".join(columns) + " |",
             "|---|" + "---|" * len(columns)]
    for name in names:
        lines.append(f"| {name} | " + " | ".join(
            rows.get(name, "-") for rows in columns.values()) + " |")
    return "\n".join(lines) + "\n"
