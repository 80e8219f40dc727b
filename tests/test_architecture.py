"""The house as docs/ARCHITECTURE.md draws it: rooms by role, imports pointing down, every module named.

The import graph is read from the source with `ast` (nothing is imported): every `import` and
`from ... import` of every module under taichi_flap/, kernels/ (installed as taichi_flap.kernels)
and cases/ (taichi_flap.cases), function-local imports included. A module is one layer above all
it imports; a room is a sub-package (or a module at the package root). Run this file as a script
to print the figures ARCHITECTURE.md quotes.
"""
import ast
from pathlib import Path
import re
import sys

ROOT = Path(__file__).resolve().parent.parent
ARCHITECTURE = ROOT / "docs" / "ARCHITECTURE.md"
PACKAGE = "taichi_flap"
# the one circle the design accepts: the Dask executor is a plugin that the executor factory loads by name
ACCEPTED_CIRCLES = [{"taichi_flap.studies.executors", "taichi_flap.studies.dask_executor"}]
MAX_ROOT_MODULES = 6  # modules loose at the package root (issue 18): the front doors only
MAX_ROOM_FLOORS = 9


def modules() -> dict:
    """{dotted name: path} of every module (a package is its __init__)."""
    out = {}
    for base, dotted in ((ROOT / PACKAGE, PACKAGE), (ROOT / "kernels", f"{PACKAGE}.kernels"),
                         (ROOT / "cases", f"{PACKAGE}.cases")):
        for path in sorted(base.rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([dotted, *parts])] = path
    return out


def import_graph(mods: dict) -> dict:
    """{module: set of the modules it imports} within the package."""
    def known(name):
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name

    graph = {m: set() for m in mods}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                targets = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in mods else stem for a in node.names]
            else:
                continue
            for target in map(known, targets):
                if target and target != mod and not mod.startswith(target + "."):
                    graph[mod].add(target)
    return graph


def circles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on.discard(w)
                component.add(w)
                if w == v:
                    break
            out.append(component)

    for v in graph:
        if v not in index:
            visit(v)
    return [c for c in out if len(c) > 1]


def layers(graph: dict) -> dict:
    """{module: layer}: 1 + the highest layer it imports (a circle shares one layer)."""
    component = {}
    for c in circles(graph):
        for m in c:
            component[m] = frozenset(c)
    memo = {}

    def layer(m):
        key = component.get(m, m)
        if key not in memo:
            members = component.get(m, {m})
            below = {t for n in members for t in graph[n]} - set(members)
            memo[key] = 1 + max((layer(t) for t in below), default=0)
        return memo[key]

    return {m: layer(m) for m in graph}


def room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def room_graph(graph: dict) -> dict:
    rooms = {room(m): set() for m in graph if m != PACKAGE}
    for m, targets in graph.items():
        for t in targets:
            if t != PACKAGE and room(m) != room(t) and m != PACKAGE:
                rooms[room(m)].add(room(t))
    return rooms


def figures() -> dict:
    mods = modules()
    graph = import_graph(mods)
    rooms = room_graph(graph)
    floors = layers(rooms)
    local = 0
    for path in mods.values():
        for fn in ast.walk(ast.parse(path.read_text())):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                local += sum(isinstance(n, (ast.Import, ast.ImportFrom)) and (
                    (isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").startswith(PACKAGE))))
                    for n in ast.walk(fn))
    return dict(
        modules=len(mods), arrows=sum(map(len, graph.values())), circles=circles(graph),
        module_layers=max(layers(graph).values()),
        root_modules=sorted(m for m, p in mods.items() if m.count(".") == 1 and p.name != "__init__.py"
                            and (ROOT / PACKAGE / (m.split(".")[1] + ".py")).is_file()),
        rooms=len(rooms), room_arrows=sum(map(len, rooms.values())), room_floors=max(floors.values()),
        two_way=sorted({tuple(sorted((a, b))) for a in rooms for b in rooms[a] if a in rooms[b]}),
        local_imports=local, floors=floors, room_imports=rooms)


def figures_text(f: dict) -> str:
    """The lines docs/ARCHITECTURE.md quotes (between its MEASURED markers)."""
    by_floor = {}
    for r, n in f["floors"].items():
        by_floor.setdefault(n, []).append(r)
    floors = "; ".join(f"{n}: {', '.join(sorted(by_floor[n]))}" for n in sorted(by_floor))
    circle = "; ".join(" ↔ ".join(sorted(c)) for c in f["circles"]) or "none"
    return "\n".join([
        f"- {f['modules']} modules (packages counted by their `__init__`), {f['arrows']} import arrows, "
        f"{len(f['circles'])} import circle ({circle}), {f['module_layers']} module layers, "
        f"{f['local_imports']} function-local import statements of the package's own modules (counted in the "
        f"graph, so none of them hides a circle);",
        f"- {len(f['root_modules'])} modules loose at the package root ({', '.join(f['root_modules'])});",
        f"- {f['rooms']} rooms, {f['room_arrows']} arrows between rooms, none two-way, {f['room_floors']} floors "
        f"(floor: rooms): {floors}.",
    ])


FIGURES = figures()


def test_no_import_circle_but_the_dask_plugin():
    assert [c for c in FIGURES["circles"] if c not in ACCEPTED_CIRCLES] == [], FIGURES["circles"]


def test_rooms_import_downwards_only():
    assert FIGURES["two_way"] == [], FIGURES["two_way"]
    assert FIGURES["room_floors"] <= MAX_ROOM_FLOORS, FIGURES["floors"]
    # the optimiser knows nothing of aerodynamics or files, the model nothing above it, the kernels
    # only the model's declarations
    rooms = FIGURES["room_imports"]
    assert rooms["optimise"] == set() and rooms["model"] == set() and rooms["kernels"] == {"model"}
    assert "engine" not in rooms["figures"] and "drivers" not in rooms["runs"]


def test_few_modules_at_the_package_root():
    assert len(FIGURES["root_modules"]) <= MAX_ROOT_MODULES, FIGURES["root_modules"]


def test_the_graph_check_can_fail():
    """A two-module circle is found, and a module is a layer above what it imports."""
    graph = {"a": {"b"}, "b": {"a"}, "c": {"a"}}
    assert circles(graph) == [{"a", "b"}]
    assert layers(graph)["c"] == 2 and layers({"x": set(), "y": {"x"}})["y"] == 2


def test_every_module_is_named_in_architecture_md():
    text = ARCHITECTURE.read_text()
    missing = []
    for mod, path in modules().items():
        if path.name == "__init__.py" and mod.count(".") > 0 and not mod.endswith("insects"):
            continue  # a package is named by its room
        if path.name == "__init__.py":
            continue
        if not re.search(rf"`{re.escape(path.stem)}\.py`|\b{re.escape(path.stem)}\.py\b", text):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, "modules that docs/ARCHITECTURE.md does not name:\n" + "\n".join(missing)


def test_architecture_md_quotes_the_measured_figures():
    text = ARCHITECTURE.read_text()
    assert figures_text(FIGURES) in text, "regenerate with: python tests/test_architecture.py --write"


if __name__ == "__main__":
    text = figures_text(FIGURES)
    print(text)
    if "--write" in sys.argv:
        doc = ARCHITECTURE.read_text()
        start, end = "<!-- measured: python tests/test_architecture.py --write -->\n", "\n<!-- end measured -->"
        if start in doc:
            head, rest = doc.split(start, 1)
            doc = head + start + text + end + rest.split(end, 1)[1]
        else:
            doc = doc.replace("MEASURED_FIGURES", start + text + end)
        ARCHITECTURE.write_text(doc)
