"""Sphinx extension of the geardyn documentation: what the site generates at build time.

* ``_generated/usage/CMD.txt``: ``geardyn CMD --help`` of every registered command, from the
  command line's own parser (so the pages never drift from the flags);
* ``_generated/commands/CMD/``: each command of :data:`RUNS` run in-process on a shipped config,
  its printed output (``stdout.txt``), the list of files it wrote (``files.txt``) and the files
  themselves under ``out/`` (figures, summaries), which the command pages show;
* a usage page under ``_generated/pages/`` for a registered command that has no page of its own
  in ``commands/`` yet, added to the commands' table of contents;
* :class:`FigureScraper`: sphinx-gallery's scraper for geardyn's figures, which are plain
  matplotlib ``Figure`` objects (never pyplot's, so the stock scraper does not see them).

Nothing generated is committed (``docs/.gitignore``).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import time
from pathlib import Path

from sphinx.errors import ExtensionError
from sphinx.util import logging

logger = logging.getLogger(__name__)

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"

#: the command runs shown on the command pages: (command, arguments as a user types them).
#: Small on purpose (the docs build runs them all): few periods, coarse grids.
RUNS = {
    "simulate": ["examples/nondimensional.toml", "--omega", "1.2", "--periods", "100",
                 "--transient", "300"],
    "params": ["examples/physical.toml"],
    "modes": ["examples/two_stage.toml"],
    "sweep": ["examples/gallery/sdof.toml", "--omega", "0.4", "1.0", "31", "--direction", "both",
              "--periods", "40", "--transient", "400"],
    "map": ["examples/physical.toml", "--speed", "4000", "20000", "9", "--param", "T1", "20", "200",
            "7", "--periods", "100", "--transient", "600"],
    "study": ["examples/nondimensional.toml", "--vary", "ka", "0", "0.2", "0.4", "--omega", "0.6",
              "2.0", "29", "--periods", "60", "--transient", "600"],
    "mesh-stiffness": ["examples/geometry.toml"],
    "orbit": ["examples/gallery/sdof.toml", "--omega", "0.6", "--period", "1"],
    "continue": ["examples/gallery/sdof.toml", "--omega", "0.4", "1.0"],
    "basins": ["examples/gallery/sdof.toml", "--omega", "0.6", "--range", "-0.5", "2.5", "-1",
               "1", "--grid", "32", "--periods", "60", "--transient", "200"],
}


def registered_commands() -> dict:
    """name -> argparse parser of every command the command line registers, in its order."""
    from geardyn.cli import build_parser
    parser = build_parser()
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            return dict(action.choices)
    raise ExtensionError("geardyn.cli.build_parser() has no subcommands")


def write_usage(commands: dict) -> None:
    d = GENERATED / "usage"
    d.mkdir(parents=True, exist_ok=True)
    for name, parser in commands.items():
        (d / f"{name}.txt").write_text(parser.format_help())


def _default_out(parser) -> str | None:
    for action in parser._actions:
        if "--out" in action.option_strings:
            return action.default
    return None


def run_command(name: str, args: list[str], parser) -> float:
    """Run ``geardyn NAME ARGS`` in-process from the repository root, into
    ``_generated/commands/NAME``; raise if it fails. Returns its wall time [s].

    The command writes into a folder of the build; the texts shown say the command's default
    ``--out`` folder instead, as a user who types the shown command line gets."""
    from geardyn.cli import main
    d = GENERATED / "commands" / name
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    out_dir = d / "out"
    default_out = _default_out(parser)
    argv = [name, *args]
    if default_out is not None:
        argv += ["--out", os.path.relpath(out_dir, ROOT)]
    stdout, stderr = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    t0 = time.perf_counter()
    try:
        os.chdir(ROOT)
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                rc = main(argv)
            except SystemExit as e:  # argparse errors exit
                rc = e.code
    finally:
        os.chdir(cwd)
    wall = time.perf_counter() - t0
    if rc:
        raise ExtensionError(f"'geardyn {' '.join(argv)}' failed with status {rc}:\n"
                             f"{stderr.getvalue()[-2000:]}")
    text = stdout.getvalue()
    if default_out is not None:
        text = text.replace(os.path.relpath(out_dir, ROOT), default_out)
    (d / "command.txt").write_text(f"geardyn {' '.join([name, *args])}\n")
    (d / "stdout.txt").write_text(text or "(prints nothing)\n")
    (d / "files.txt").write_text(_listing(out_dir, default_out))
    return wall


def _listing(out_dir: Path, default_out: str | None) -> str:
    """The files a command wrote: top-level files, and each folder with its number of files."""
    if not out_dir.exists():
        return "(no files)\n"
    lines = [f"{default_out}/"]
    for p in sorted(out_dir.iterdir()):
        if p.is_dir():
            n = sum(1 for f in p.rglob("*") if f.is_file())
            lines.append(f"    {p.name}/  ({n} files)")
        else:
            lines.append(f"    {p.name}")
    return "\n".join(lines) + "\n"


def _auto_page(name: str) -> str:
    return (f"# `geardyn {name}`\n\n"
            "The command's own help (generated from its parser at build time):\n\n"
            f"```{{literalinclude}} ../usage/{name}.txt\n:language: text\n```\n")


def on_builder_inited(app) -> None:
    commands = registered_commands()
    write_usage(commands)
    unknown = sorted(set(RUNS) - set(commands))
    if unknown:
        logger.warning(f"geardyn_docs.RUNS names commands the command line does not register: "
                       f"{', '.join(unknown)}")
    for name, args in RUNS.items():
        if name in commands:
            wall = run_command(name, args, commands[name])
            logger.info(f"geardyn {name}: {wall:.1f} s")
    pages = GENERATED / "pages"
    shutil.rmtree(pages, ignore_errors=True)
    missing = [n for n in commands if not (DOCS / "commands" / f"{n}.md").exists()]
    if missing:
        pages.mkdir(parents=True)
        for n in missing:
            (pages / f"{n}.md").write_text(_auto_page(n))
    app.geardyn_missing_pages = missing  # read by on_source_read


def undocumented_modules() -> list[str]:
    """(name, is a package) of the public modules that no page of ``api/`` documents."""
    import pkgutil

    import geardyn
    named = set()
    for page in (DOCS / "api").glob("*.md"):
        named |= set(re.findall(r"automodule:: ([\w.]+)", page.read_text()))
    out = []
    for info in pkgutil.walk_packages(geardyn.__path__, "geardyn."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts) or info.name in named:
            continue
        out.append((info.name, info.ispkg))
    return sorted(out)


def on_source_read(app, docname, source) -> None:
    """Add the generated usage pages to the table of contents of ``commands/index``, and the
    modules no API page names yet to the end of ``api/index`` (so the reference stays
    complete)."""
    if docname == "api/index":
        extra = undocumented_modules()
        if extra:
            body = "\n".join(f".. automodule:: {m}" + ("\n   :no-members:" if pkg else "")
                             for m, pkg in extra)  # a package's members are its modules' own
            source[0] += ("\n\n## Other modules\n\n"
                          f"```{{eval-rst}}\n{body}\n```\n")
        return
    if docname != "commands/index":
        return
    missing = getattr(app, "geardyn_missing_pages", [])
    if missing:
        entries = "\n".join(f"/_generated/pages/{n}" for n in missing)
        source[0] += f"\n\n```{{toctree}}\n:maxdepth: 1\n\n{entries}\n```\n"


# ---- docstrings ----------------------------------------------------------------------------------
_INLINE_LITERAL = re.compile(r"(``.*?``)")


def _escape_pipes(line: str) -> str:
    """``|y|`` in prose is an absolute value, not a reStructuredText substitution: escape the
    bars outside inline literals."""
    parts = _INLINE_LITERAL.split(line)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def tidy_docstring(app, what, name, obj, options, lines) -> None:
    """Make the docstrings' plain-text conventions valid reStructuredText (after napoleon):
    bars of absolute values escaped (outside literal blocks and inline literals), and a blank
    line between a field list and a paragraph that follows it directly."""
    out = []
    literal_base = None  # indentation of the paragraph that opened a literal block
    for line in lines:
        stripped = line.strip()
        if literal_base is not None:
            if stripped and _indent(line) <= literal_base:
                literal_base = None
            else:
                out.append(line)
                continue
        if (stripped and _indent(line) == 0 and not stripped.startswith(":") and out
                and out[-1].strip() and (out[-1].startswith(":") or
                                         (out[-1][:1].isspace() and _in_field_list(out)))):
            out.append("")
        out.append(_escape_pipes(line))
        if stripped.endswith("::"):
            literal_base = _indent(line)
    lines[:] = out


def _in_field_list(out: list[str]) -> bool:
    """Whether the last lines of ``out`` continue a field (``:param x: ...`` and its indented
    continuation lines)."""
    for prev in reversed(out):
        if not prev.strip():
            return False
        if not prev[:1].isspace():
            return prev.startswith(":")
    return False


# ---- sphinx-gallery ------------------------------------------------------------------------------
_SEEN: dict[str, list] = {}  # example file -> the figures already shown (kept alive: ids stay)


class FigureScraper:
    """Collect, after each code block of a gallery example, every matplotlib ``Figure`` the
    example's variables hold (directly, as an Axes' figure, or in a list, tuple or array) that
    was not shown before. geardyn's plot functions return plain Figures, not pyplot's, which
    the ``matplotlib`` scraper (listed first) covers."""

    def __repr__(self) -> str:  # a stable value for Sphinx's configuration cache
        return "geardyn_docs.FigureScraper()"

    def __call__(self, block, block_vars, gallery_conf, **kwargs):
        import numpy as np
        from matplotlib.axes import Axes
        from matplotlib.figure import Figure
        from sphinx_gallery.scrapers import figure_rst

        seen = _SEEN.setdefault(str(block_vars["src_file"]), [])
        found = []

        def visit(v):
            if isinstance(v, Axes):
                v = v.figure
            if isinstance(v, Figure):
                pyplot = v.canvas.manager is not None or hasattr(v, "number")  # even closed
                if not pyplot and not any(v is s for s in seen + found):
                    found.append(v)
            elif isinstance(v, (list, tuple)) or (isinstance(v, np.ndarray) and v.dtype == object):
                for x in (v.flat if isinstance(v, np.ndarray) else v):
                    visit(x)

        for name, value in list(block_vars["example_globals"].items()):
            if not name.startswith("_"):
                visit(value)
        paths = []
        for fig in found:
            path = next(block_vars["image_path_iterator"])
            fig.savefig(path, dpi=90)
            paths.append(path)
        seen.extend(found)
        return figure_rst(paths, gallery_conf["src_dir"])


def setup(app):
    # after sphinx-gallery's own builder-inited handler (priority 500): the gallery first
    app.connect("builder-inited", on_builder_inited, priority=600)
    app.connect("source-read", on_source_read)
    app.connect("autodoc-process-docstring", tidy_docstring, priority=600)  # after napoleon
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
