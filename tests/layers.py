"""The package's imports, read from its code: which heli_cosim modules each module imports
(function-level imports included), what each subpackage's docstring allows ("May import:
..."), and the layer picture of docs/architecture.md, generated from them:

    python tests/layers.py        # prints the Mermaid picture docs/architecture.md holds
"""
import ast
import re
from pathlib import Path

import heli_cosim

PACKAGE = Path(heli_cosim.__file__).parent
# modules at the package's top level that are not a layer of their own: leaves every layer
# may use (errors, cache, version) and the FMU sources, which import nothing of ours
TOP_LEAVES = {"errors", "cache", "version", "fmus"}


def module_name(path):
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path):
    """The heli_cosim modules a file imports (dotted, relative to heli_cosim)."""
    return imports_in(module_name(path), path.read_text(), path.name == "__init__.py")


def imports_in(name, source, is_package=False):
    """The heli_cosim modules that the source of module ``name`` imports."""
    package = name.split(".") if is_package else name.split(".")[:-1]
    if name == "":
        package = []
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                target = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.split(".")[0] == "heli_cosim":
                target = node.module.split(".")[1:]
            else:
                continue
            if node.module is None or not node.level and len(target) == 0:
                found.update(".".join(target + [alias.name]) for alias in node.names)
            else:
                found.add(".".join(target))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "heli_cosim":
                    found.add(".".join(alias.name.split(".")[1:]))
    return {f for f in found if f}


def modules():
    return {module_name(p): p for p in PACKAGE.rglob("*.py")
            if "fmus" not in p.relative_to(PACKAGE).parts}


def allowed(subpackage):
    doc = ast.get_docstring(ast.parse((PACKAGE / subpackage / "__init__.py").read_text()))
    match = re.search(r"May import:\s*(.+)", doc or "")
    assert match, f"heli_cosim.{subpackage}'s docstring says nothing of what it may import"
    return {word.strip() for word in match.group(1).split(",")}


def layer(target):
    return target.split(".")[0]


def against_layering(name, targets):
    """The imports of module ``name`` that its subpackage may not make."""
    if "." not in name:
        return []
    may = allowed(layer(name)) | {layer(name)}
    return [f"heli_cosim.{name} imports heli_cosim.{t}" for t in sorted(targets)
            if layer(t) not in may]


def layer_graph():
    """subpackage -> the subpackages and top-level modules its modules import."""
    graph = {}
    for name, path in modules().items():
        if "." not in name:
            continue
        graph.setdefault(layer(name), set()).update(
            layer(t) for t in imports_of(path) if layer(t) != layer(name))
    return graph


def mermaid():
    """The layers as a Mermaid flowchart: one box a subpackage with its modules, an arrow
    for every import between two of them (the foundations, which every layer may use,
    left out of the arrows and shown once)."""
    graph = layer_graph()
    order = ["cli", "api", "validation", "campaigns", "simulation", "fmi", "analysis", "build"]
    assert set(graph) <= set(order), sorted(set(graph) - set(order))
    lines = ["```mermaid", "flowchart TD"]
    for sub in order:
        names = sorted(n.split(".", 1)[1] for n in modules() if n.startswith(sub + ".")
                       and not n.endswith("__main__"))
        lines.append(f'    {sub}["<b>{sub}</b><br/>{" · ".join(names)}"]')
    lines.append('    base["<b>foundations</b><br/>errors · cache · version · fmus"]')
    for sub in order:
        for target in sorted(graph.get(sub, ()), ):
            if target in order:
                lines.append(f"    {sub} --> {target}")
    for sub in ("fmi", "analysis", "build"):
        lines.append(f"    {sub} -.-> base")
    lines.append("```")
    return "\n".join(lines)


if __name__ == "__main__":
    print(mermaid())
