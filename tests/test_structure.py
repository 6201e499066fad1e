"""Structure of the source tree: module and function sizes, and an import graph without cycles.

Both checks read the source (``ast``), import nothing. The allow-lists name what is still too
long, each with its reason; they may only shrink: an entry that no longer applies fails too.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "granucol"
MAX_MODULE_LINES = 450
MAX_FUNCTION_LINES = 80

#: modules still over MAX_MODULE_LINES (path relative to src/granucol) and why
LONG_MODULES: dict[str, str] = {}

#: functions still over MAX_FUNCTION_LINES ("path:qualified name") and why
LONG_FUNCTIONS: dict[str, str] = {}

#: import cycles that remain: each found cycle (strongly connected component) must lie
#: inside one of these module sets
CYCLES: dict[frozenset[str], str] = {}


def _modules() -> dict[str, Path]:
    root = SRC / PACKAGE
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _functions(tree: ast.AST):
    """(qualified name, lines) of every function, methods as Class.method."""
    def walk(node: ast.AST, prefix: str):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = prefix + child.name
                yield name, child.end_lineno - child.lineno + 1
                yield from walk(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, prefix + child.name + ".")
            else:
                yield from walk(child, prefix)

    yield from walk(tree, "")


def _sizes() -> tuple[dict[str, int], dict[str, int]]:
    modules, functions = {}, {}
    root = SRC / PACKAGE
    for path in _modules().values():
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(root).as_posix()
        modules[rel] = len(text.splitlines())
        for name, lines in _functions(ast.parse(text)):
            functions[f"{rel}:{name}"] = max(lines, functions.get(f"{rel}:{name}", 0))
    return modules, functions


def _within_allow_list(sizes: dict[str, int], limit: int, allowed: dict[str, str],
                       name: str) -> None:
    """Everything over ``limit`` is in ``allowed``, and everything in ``allowed`` still is."""
    long = {k for k, n in sizes.items() if n > limit}
    assert long <= set(allowed), {k: sizes[k] for k in long - set(allowed)}
    stale = set(allowed) - long
    assert not stale, f"now short enough (or gone): remove from {name}: {stale}"


def test_no_module_over_the_limit():
    modules, _ = _sizes()
    _within_allow_list(modules, MAX_MODULE_LINES, LONG_MODULES, "LONG_MODULES")


def test_no_function_over_the_limit():
    _, functions = _sizes()
    _within_allow_list(functions, MAX_FUNCTION_LINES, LONG_FUNCTIONS, "LONG_FUNCTIONS")


# ------------------------------------------------------------------ imports


def _type_checking_only(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _imports(module: str, path: Path, known: set[str]) -> set[str]:
    """Modules of the package that ``module`` imports anywhere (functions included), also
    through ``importlib.import_module("...")`` strings; imports under TYPE_CHECKING do not run.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    targets: set[str] = set()
    skip: set[int] = set()
    for node in ast.walk(tree):
        if _type_checking_only(node):
            skip.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".") if is_package else module.split(".")[:-1]
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                targets.add(sub if sub in known else base)
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)):
            targets.add(node.args[0].value)
    return {t for t in targets if t in known and t != module}


def _import_graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {m: _imports(m, p, known) for m, p in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [frozenset("abc")]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_relative_and_string_imports_are_edges(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("from . import b\nfrom .c import x\nimport importlib\n"
                      "def f():\n    importlib.import_module('p.d')\n")
    assert _imports("p.m", source, {"p", "p.b", "p.c", "p.d", "p.m"}) == {"p.b", "p.c", "p.d"}


def test_import_graph_has_no_cycle():
    cycles = _cycles(_import_graph())
    new = [sorted(c) for c in cycles if not any(c <= allowed for allowed in CYCLES)]
    assert not new, new
    stale = [sorted(a) for a in CYCLES if not any(c <= a for c in cycles)]
    assert not stale, f"gone: remove from CYCLES: {stale}"


def _package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The import graph between the packages and top-level modules of granucol (its own
    ``__init__``, the facade that re-exports them, left out)."""
    def top(module: str) -> str:
        return ".".join(module.split(".")[:2])

    out: dict[str, set[str]] = {}
    for module, targets in graph.items():
        if module == PACKAGE:
            continue
        out.setdefault(top(module), set()).update(
            top(t) for t in targets if t != PACKAGE and top(t) != top(module))
    for targets in list(out.values()):
        for t in targets:
            out.setdefault(t, set())
    return out


def test_no_package_imports_one_that_imports_it_back():
    """A package (``granucol.mobilization``, ``granucol.fem``, ...) never imports one that
    imports it, lazily inside a function included: the layers stay layers."""
    packages = _package_graph(_import_graph())
    assert "granucol.mobilization" in packages and "granucol.fem" in packages
    assert not _cycles(packages), [sorted(c) for c in _cycles(packages)]


def test_the_package_graph_collapses_modules():
    graph = {"granucol": {"granucol.a"}, "granucol.a.x": {"granucol.b.y", "granucol"},
             "granucol.b.y": {"granucol.a"}, "granucol.a": set()}
    assert _cycles(_package_graph(graph)) == [frozenset({"granucol.a", "granucol.b"})]


# ------------------------------------------------- library errors name no CLI flag

def _flag_fields(tree: ast.AST) -> list[str]:
    """``field=`` keywords whose value is a string starting with ``--``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "field":
            value = node.value
            text = value.value if isinstance(value, ast.Constant) else (
                value.values[0].value if isinstance(value, ast.JoinedStr) and value.values
                and isinstance(value.values[0], ast.Constant) else None)
            if isinstance(text, str) and text.startswith("--"):
                out.append(text)
    return out


def test_the_flag_finder_finds_flags():
    tree = ast.parse('InputError("x", field="--steps")\nInputError("x", field=f"--{name}")\n'
                     'InputError("x", field="steps")\n')
    assert _flag_fields(tree) == ["--steps", "--"]


def test_library_errors_name_parameters_not_flags():
    """Outside cli/ an InputError names the case key or the Python parameter; the commands
    map parameters to their options (``granucol.cli.common.option_names``)."""
    root = SRC / PACKAGE
    found = {}
    for path in _modules().values():
        rel = path.relative_to(root).as_posix()
        if rel.startswith("cli/"):
            continue
        flags = _flag_fields(ast.parse(path.read_text(encoding="utf-8")))
        if flags:
            found[rel] = flags
    assert not found, found
