"""The package's import graph: no module imports itself through others (at module level
or inside a function), none edits sys.path, and each imports where its dependencies are
installed; one that needs an optional package this venv lacks fails on that package alone,
and every other module and name it imports is there."""

import ast
import importlib
import importlib.util
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "skylane_research"


def module_name(path: Path) -> str:
    """`skylane_research.a.b` of PACKAGE/a/b.py (the package itself for __init__.py)."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported_modules(name: str) -> set[str]:
    """The package's modules that module `name` imports anywhere in its code."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package) \
                if node.level else node.module
            # `from . import claims` imports a module; `from .x import y` imports x.
            found |= {f"{base}.{a.name}" for a in node.names} | {base}
    return found & MODULES.keys()


def cycle_from(start: str, graph: dict[str, set[str]]) -> list[str] | None:
    """A chain of imports leading from `start` back to it, if there is one."""
    stack = [(start, [start])]
    seen = set()
    while stack:
        name, chain = stack.pop()
        for nxt in graph[name]:
            if nxt == start:
                return chain + [start]
            if nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, chain + [nxt]))
    return None


def test_the_search_finds_a_circle_of_three():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycle_from("a", graph) == ["a", "b", "c", "a"]
    assert cycle_from("d", graph) is None


def test_no_module_imports_itself_through_others():
    graph = {name: imported_modules(name) for name in MODULES}
    assert graph["skylane_research.reproduce.cli"]  # the graph sees relative imports
    cycles = [c for c in (cycle_from(name, graph) for name in MODULES) if c]
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_module_edits_sys_path():
    editing = [name for name, path in MODULES.items() if "sys.path" in path.read_text()]
    assert not editing


# What the modules import from outside the standard library and the project's venv.
OPTIONAL = ("torch", "stable_baselines3", "safetensors")


def optional(error: ModuleNotFoundError) -> bool:
    """Whether an import failed on one of the OPTIONAL packages."""
    return (error.name or "").partition(".")[0] in OPTIONAL


def assert_imports_resolve(name: str) -> None:
    """Every module module `name` imports, and every name it imports from one, exists, the
    OPTIONAL packages (and the package's modules that need them) aside."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            wanted = [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package) \
                if node.level else node.module
            wanted = [(base, [a.name for a in node.names])]
        else:
            continue
        for module_name, names in wanted:
            if module_name.partition(".")[0] in OPTIONAL:
                continue
            try:
                module = importlib.import_module(module_name)
            except ModuleNotFoundError as error:
                assert optional(error) and module_name in MODULES, f"{name}: {error}"
                continue
            for attribute in names:
                found = hasattr(module, attribute) or hasattr(module, "__path__") \
                    and importlib.util.find_spec(f"{module_name}.{attribute}") is not None
                assert found, f"{name}: from {module_name} import {attribute}: no such name"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_each_module_imports(name):
    source = MODULES[name].read_text()
    missing = [m for m in OPTIONAL if f"import {m}" in source or f"from {m}" in source
               if importlib.util.find_spec(m) is None]
    if not missing:
        importlib.import_module(name)
        return
    # Not skipped: without its optional packages (scripts/requirements-sb3.txt) the module
    # must fail on one of them and on nothing else.
    with pytest.raises(ModuleNotFoundError) as failed:
        importlib.import_module(name)
    assert optional(failed.value), f"{name} needs {failed.value.name}, not only {missing}"
    assert_imports_resolve(name)
