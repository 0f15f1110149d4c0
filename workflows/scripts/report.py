"""Write ``report.md`` and ``report.html``: the table of ``summary.nc`` and every figure.

Usage: ``python report.py SUMMARY.nc FIGURE.png ... --md report.md --html report.html``.
Figures are linked by their path relative to the report's folder. Both files are rendered
from the same blocks (no Markdown converter needed).
"""

from __future__ import annotations

import argparse
import html
import os
from collections.abc import Sequence
from pathlib import Path

import xarray as xr

from hydrotools.io import atomic_path, open_dataset

#: a block: ("h2", text) | ("table", header, rows) | ("figure", caption, path)
Block = tuple


def fmt(value: float) -> str:
    """A figure in the report's tables: 4 significant digits."""
    return f"{value:.4g}"


def blocks(summary: xr.Dataset, figures: Sequence[str], base: Path) -> list[Block]:
    """The report's content: a table per group of ``summary``, then the figures by folder.

    Parameters
    ----------
    summary : xarray.Dataset
        The ``summary.nc`` dataset (variables with ``units``, ``long_name``, ``group``).
    figures : sequence of str
        PNG paths.
    base : Path
        The report's folder (figure links are relative to it).

    Returns
    -------
    list of tuple
        Headings, tables and figures in order.
    """
    out: list[Block] = [("h2", "Validation figures")]
    groups: dict[str, list[str]] = {}
    for name, var in summary.data_vars.items():
        groups.setdefault(var.attrs["group"], []).append(str(name))
    for group, names in groups.items():
        out.append(("h3", group))
        rows = []
        for name in names:
            var = summary[name]
            if var.ndim == 0:
                rows.append([var.attrs["long_name"], fmt(float(var)), var.attrs["units"], name])
            else:
                dim = var.dims[0]
                coord = summary[dim]
                unit = "" if coord.attrs["units"] == "1" else " " + coord.attrs["units"]
                for c, v in zip(coord.values, var.values, strict=True):
                    label = f"{var.attrs['long_name']} at {dim} = {fmt(c)}{unit}"
                    rows.append([label, fmt(v), var.attrs["units"], name])
        out.append(("table", ["figure", "value", "units", "variable"], rows))
    out.append(("h2", "Figures"))
    folder = None
    for fig in sorted(figures):
        rel = Path(os.path.relpath(fig, base))
        if rel.parent != folder:
            folder = rel.parent
            out.append(("h3", str(folder)))
        out.append(("figure", rel.stem.replace("_", " "), rel.as_posix()))
    return out


def markdown(content: Sequence[Block], title: str) -> str:
    """Render the blocks as Markdown."""
    lines = [f"# {title}", ""]
    for block in content:
        if block[0] in ("h2", "h3"):
            lines += [("## " if block[0] == "h2" else "### ") + block[1], ""]
        elif block[0] == "table":
            header, rows = block[1], block[2]
            lines.append("| " + " | ".join(header) + " |")
            lines.append("|" + "---|" * len(header))
            for r in rows:
                cells = [f"`{c}`" if i == 3 else c.replace("|", "\\|") for i, c in enumerate(r)]
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
        else:
            lines += [f"![{block[1]}]({block[2]})", ""]
    return "\n".join(lines)


def to_html(content: Sequence[Block], title: str) -> str:
    """Render the blocks as a standalone HTML page."""
    e = html.escape
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px}"
        "img{max-width:100%}</style>",
        f"</head><body><h1>{e(title)}</h1>",
    ]
    for block in content:
        if block[0] in ("h2", "h3"):
            parts.append(f"<{block[0]}>{e(block[1])}</{block[0]}>")
        elif block[0] == "table":
            parts.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in block[1]) + "</tr>")
            parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in block[2]]
            parts.append("</table>")
        else:
            parts.append(
                f'<figure><img src="{e(block[2])}" alt="{e(block[1])}">'
                f"<figcaption>{e(block[1])}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary")
    ap.add_argument("figures", nargs="*")
    ap.add_argument("--md", required=True)
    ap.add_argument("--html", required=True)
    args = ap.parse_args(argv)
    title = "hydrotools pipeline report"
    content = blocks(open_dataset(args.summary), args.figures, Path(args.md).parent)
    for path, text in ((args.md, markdown(content, title)), (args.html, to_html(content, title))):
        with atomic_path(path) as tmp:
            Path(tmp).write_text(text)
    print(f"wrote {args.md} and {args.html}: {len(args.figures)} figures")


if __name__ == "__main__":
    main()
