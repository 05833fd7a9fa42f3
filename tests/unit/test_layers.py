"""The three layers, checked on the source: the library imports no ROS, the CLI imports it only inside
functions, and no import cycle runs through `rotor_rig`, `nodes` and `bench`.

Every module is parsed with `ast` (nothing is imported), and every import counts: module level, inside
functions, under ``if TYPE_CHECKING``, and ``importlib.import_module("literal")``. Relative imports are
resolved; a package's ``__init__.py`` is the package itself; ``from pkg import name`` is an import of the
submodule ``pkg.name`` where there is one, else of ``pkg``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("rotor_rig", "nodes", "bench")
CLI = "rotor_rig.cli"
# Top-level names of ROS 2 (rclpy, its middleware and message packages) and of the ROS node layer.
ROS = frozenset({"rclpy", "rmw", "rotor_rig_msgs", "std_msgs", "std_srvs", "builtin_interfaces",
                 "rosgraph_msgs", "diagnostic_msgs", "sensor_msgs", "rcl_interfaces", "nodes"})
ROS_PREFIXES = ("rosidl", "rmw")


@dataclass(frozen=True)
class Import:
    """One import in a module: what it names (absolute), where, and whether it runs at import time."""

    module: str  # the importing module, e.g. rotor_rig.cli.rig.run
    path: Path
    line: int
    target: str  # the imported module, resolved, e.g. rotor_rig.recording
    module_level: bool

    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line} ({self.module}) imports {self.target}"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    found = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            found[_module_name(path)] = path
    return found


def _resolve(module: str, path: Path, level: int, name: str | None) -> str:
    """The absolute module of ``from <level dots><name> import ...`` in ``module``."""
    if level == 0:
        return name or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _imports(module: str, path: Path, known: set[str]) -> list[Import]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[Import] = []

    def visit(node: ast.AST, module_level: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = module_level and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                             ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend(Import(module, path, child.lineno, a.name, inside) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = _resolve(module, path, child.level, child.module)
                for a in child.names:
                    sub = f"{base}.{a.name}"
                    out.append(Import(module, path, child.lineno, sub if sub in known else base, inside))
            elif (isinstance(child, ast.Call) and isinstance(child.func, ast.Attribute)
                  and child.func.attr == "import_module" and child.args
                  and isinstance(child.args[0], ast.Constant) and isinstance(child.args[0].value, str)):
                out.append(Import(module, path, child.lineno, child.args[0].value, inside))
            visit(child, inside)

    visit(tree, True)
    return out


def _all_imports() -> tuple[dict[str, Path], list[Import]]:
    modules = _modules()
    known = set(modules)
    return modules, [i for m, p in modules.items() for i in _imports(m, p, known)]


def _is_ros(target: str) -> bool:
    top = target.split(".")[0]
    return top in ROS or top.startswith(ROS_PREFIXES)


def _in(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def test_the_library_imports_no_ros() -> None:
    _, imports = _all_imports()
    bad = list(dict.fromkeys(i.where() for i in imports
                             if _in(i.module, "rotor_rig") and not _in(i.module, CLI) and _is_ros(i.target)))
    assert not bad, "ROS imported in the ROS-free library (only rotor_rig/cli may, inside functions):\n" + \
        "\n".join(bad)


def test_the_cli_imports_ros_only_inside_functions() -> None:
    _, imports = _all_imports()
    bad = list(dict.fromkeys(i.where() for i in imports
                             if _in(i.module, CLI) and i.module_level and _is_ros(i.target)))
    assert not bad, "ROS imported at module level in rotor_rig/cli (import it inside the command):\n" + \
        "\n".join(bad)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return found


def test_no_import_cycle() -> None:
    modules, imports = _all_imports()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    lines: dict[tuple[str, str], Import] = {}
    for i in imports:
        if i.target in modules and i.target != i.module:  # a package's own names are no cycle
            graph[i.module].add(i.target)
            lines.setdefault((i.module, i.target), i)
    cycles = _cycles(graph)
    text = []
    for comp in cycles:
        members = set(comp)
        edges = [lines[(a, b)].where() for a in comp for b in sorted(graph[a]) if b in members]
        text.append("cycle among " + ", ".join(comp) + ":\n  " + "\n  ".join(edges))
    assert not cycles, "import cycles (function-level imports included):\n" + "\n".join(text)


def test_the_parser_sees_the_imports_it_must() -> None:
    """The checks above are only as good as the parsing: a function-level import, a relative one and a
    submodule named in ``from . import`` are all found."""
    modules, imports = _all_imports()
    targets = {(i.module, i.target, i.module_level) for i in imports}
    assert (CLI, "rotor_rig.cli.analysis", False) in targets  # from . import analysis, inside build_parser
    assert ("rotor_rig.cli.bench", "bench.solver_rtf", False) in targets  # importlib.import_module(...)
    assert ("rotor_rig.cli._common", "rotor_rig.errors", True) in targets  # from ..errors import ...
    assert "rotor_rig.cli.rig.run" in modules
