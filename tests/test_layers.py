"""The layers of docs/architecture.md hold: a module imports at its top only from its own layer
or the layers below it, and the modules' top-level imports form no cycle.

base (settings, errors, _version, io: atomic, all-or-nothing files) -> model -> numerics ->
analyses -> interfaces. Imports inside a function are allowed upwards only where the
architecture says so: a result's ``.plot()`` / ``.save()`` / ``_repr_*`` loading the figures
and the files of the interface layer, and the package's lazy public names."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "geardyn"

LAYERS = ["base", "model", "numerics", "analyses", "interfaces"]
ANALYSES = ("simulate", "modes", "analysis", "sweep", "continuation", "paper", "basins")
INTERFACES = ("cli", "commands", "plots", "report", "explorer", "reprs")


def layer_of(module: str) -> str:
    """The layer of ``geardyn.a.b``."""
    parts = module.split(".")[1:]
    if not parts or parts == ["__init__"]:
        return "package"
    head = parts[0]
    if head in ("settings", "errors", "_version", "io"):
        return "base"
    if head == "model":
        return "model"
    if head == "numerics":
        return "numerics"
    if head in INTERFACES:
        return "interfaces"
    if head in ANALYSES:
        return "analyses"
    raise AssertionError(f"{module}: in no layer; add it to tests/test_layers.py and to "
                         "docs/architecture.md")


def modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        yield name, path


def _resolve(module: str, is_pkg: bool, node: ast.ImportFrom) -> list[str]:
    if node.level == 0:
        base = node.module or ""
    else:
        parts = module.split(".")
        keep = parts if is_pkg else parts[:-1]
        keep = keep[: len(keep) - (node.level - 1)]
        base = ".".join(keep + ([node.module] if node.module else []))
    if not base.startswith("geardyn"):
        return []
    if node.module is None:  # from . import a, b
        return [f"{base}.{a.name}" for a in node.names]
    return [base]


def imports(module: str, path: Path, top_only: bool):
    """(imported geardyn module, line) of ``module``; ``top_only``: outside functions."""
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            fn = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                   ast.Lambda))
            if isinstance(child, ast.Import) and not (top_only and in_function):
                out.extend((a.name, child.lineno) for a in child.names
                           if a.name.startswith("geardyn"))
            elif isinstance(child, ast.ImportFrom) and not (top_only and in_function):
                out.extend((m, child.lineno) for m in _resolve(module, is_pkg, child))
            visit(child, fn)
    visit(tree, False)
    return out


def _known(name: str, names: set[str]) -> str:
    """The module ``name`` denotes (``geardyn.a.b.func`` -> ``geardyn.a.b``)."""
    while name not in names and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def _edges(top_only: bool):
    """(module, line, its layer, imported module, its layer) of every geardyn import of every
    module but the package's own (``top_only``: outside functions)."""
    mods = dict(modules())
    names = set(mods)
    for mod, path in mods.items():
        lm = layer_of(mod)
        if lm == "package":
            continue
        for imp, line in imports(mod, path, top_only=top_only):
            target = _known(imp, names)
            yield mod, line, lm, imp, target, layer_of(target)


def test_no_module_imports_from_a_layer_above_it():
    bad = []
    for mod, line, lm, imp, target, lt in _edges(top_only=True):
        if lt == "package":
            bad.append(f"{mod}:{line} imports the package top level ({imp})")
        elif LAYERS.index(lt) > LAYERS.index(lm):
            bad.append(f"{mod}:{line} ({lm}) imports {target} ({lt})")
    assert not bad, "\n".join(bad)


def test_lazy_upward_imports_only_into_the_interface_layer():
    """Inside functions, a lower layer may reach up only to the interface layer's figures and
    files (``.plot()``, ``.save()``), never e.g. the model into the numerics."""
    bad = []
    for mod, line, lm, _imp, target, lt in _edges(top_only=False):
        if lt in ("package", "interfaces") or lt == lm:
            continue
        if LAYERS.index(lt) > LAYERS.index(lm):
            bad.append(f"{mod}:{line} ({lm}) imports {target} ({lt}) inside a function")
    assert not bad, "\n".join(bad)


def _cycles(graph: dict) -> list[list[str]]:
    """The cycles a depth-first search of ``graph`` (module -> imported modules) closes."""
    state, stack, cycles = {}, [], []

    def dfs(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                dfs(t)
        stack.pop()
        state[m] = 2
    for m in sorted(graph):
        if m not in state:
            dfs(m)
    return cycles


def _graph(top_only: bool) -> dict:
    mods = dict(modules())
    names = set(mods)
    graph = {m: {_known(i, names) for i, _ in imports(m, p, top_only=top_only)} - {m}
             for m, p in mods.items()}
    # a package imports its submodules and they import their siblings: cycles through a
    # package's __init__ re-exports are the package's own, so leave the packages out
    return {m: {t for t in ts if not (SRC.parent / Path(*t.split("."))).is_dir()}
            for m, ts in graph.items() if not (SRC.parent / Path(*m.split("."))).is_dir()}


def test_no_import_cycle_at_module_level():
    cycles = _cycles(_graph(top_only=True))
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_no_import_cycle_counting_imports_inside_functions():
    """A function-level import is an import too: a module that a lower one reaches from inside
    a function must not reach back (a result's ``.plot()`` loads the figures, so the figures
    take what they read of a result from a module below it, never the analysis itself)."""
    cycles = _cycles(_graph(top_only=False))
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_the_layer_lists_name_only_what_exists():
    for name in ANALYSES + INTERFACES:
        assert (SRC / name).is_dir() or (SRC / f"{name}.py").is_file(), \
            f"tests/test_layers.py lists geardyn.{name}, which does not exist"


def test_the_cycle_check_would_catch_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_the_layer_rules_would_catch_an_upward_import(tmp_path):
    """The checker itself: a model module importing the numerics is reported."""
    p = tmp_path / "fake.py"
    p.write_text("from ..numerics import linear\n\ndef f():\n    from ..plots import x\n")
    found = imports("geardyn.model.fake", p, top_only=True)
    assert found == [("geardyn.numerics", 1)]
    assert ("geardyn.plots", 4) in imports("geardyn.model.fake", p, top_only=False)
    assert LAYERS.index(layer_of("geardyn.numerics.linear")) > LAYERS.index(
        layer_of("geardyn.model.fake"))
