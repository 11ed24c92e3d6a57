"""Shared by the bench scripts: a results table on stdout and a JSON file beside it."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table


def commit() -> str:
    import subprocess

    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                             cwd=Path(__file__).parent)  # fmt: skip
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def machine() -> dict:
    return {
        "commit": commit(),
        "python": platform.python_version(),
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "date": time.strftime("%Y-%m-%d"),
    }


def add_out(parser):
    """Every bench's `--out FOLDER` (default bench/results): where its JSON goes."""
    parser.add_argument("--out", default=None, help="folder for the JSON (default bench/results)")
    return parser


def parse_out(description: str | None) -> str | None:
    """`--out` for a bench with no other options."""
    import argparse

    parser = argparse.ArgumentParser(description=(description or "").split("\n\n")[0])
    return add_out(parser).parse_args().out


def report(
    name: str,
    columns: list[str],
    rows: list[list],
    extra: dict | None = None,
    out_dir: str | Path | None = None,
) -> Path:
    """Print `rows` as a table and write <out_dir>/<name>.json (default bench/results), with the
    machine, the commit and the date."""
    table = Table(title=name)
    for column in columns:
        table.add_column(column)
    for row in rows:
        table.add_row(*[f"{v:.4g}" if isinstance(v, float) else str(v) for v in row])
    Console().print(table)
    out = Path(out_dir or Path(__file__).parent / "results") / f"{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    records = [dict(zip(columns, row, strict=True)) for row in rows]
    out.write_text(json.dumps({"machine": machine(), "rows": records, **(extra or {})}, indent=2))
    print(f"wrote {out}")
    return out
