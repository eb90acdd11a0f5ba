"""One direction of imports: datasets/ at the bottom, algorithms/ above it, benchmark/ on top,
and no import circle between files. Every import counts, lazy ones inside functions too."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("datasets", "algorithms", "benchmark")  # each may import only the ones before it


def project_imports() -> dict[str, set[str]]:
    """module -> the project modules it imports (`from a import b` counts `a.b` when that is a module)."""
    modules = {".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"): p
               for layer in LAYERS for p in (ROOT / layer).rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                          for a in node.names}
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def test_each_layer_imports_only_the_layers_below():
    wrong = []
    for module, imported in project_imports().items():
        allowed = LAYERS[:LAYERS.index(module.split(".")[0]) + 1]
        wrong += [f"{module} -> {m}" for m in sorted(imported) if m.split(".")[0] not in allowed]
    assert not wrong, "imports against the layers:\n" + "\n".join(wrong)


def test_no_import_circle_between_files():
    graph = project_imports()
    state: dict[str, int] = {}  # 1 on the path, 2 done

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                raise AssertionError("import circle: " + " -> ".join(path[path.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
