"""The package's import graph: each module's layer (1 + the highest layer it imports from), its size,
and any cycle. Every import counts, those inside functions too.

    .venv/bin/python scripts/import_layers.py            # this checkout
    .venv/bin/python scripts/import_layers.py e7f3f73    # a commit (read with git show)
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = "stlreach_lite"


def sources(commit: str | None) -> dict[str, str]:
    if commit is None:
        return {p.stem: p.read_text() for p in Path(PACKAGE).glob("*.py") if p.stem != "__main__"}
    names = subprocess.run(["git", "ls-tree", "--name-only", commit, f"{PACKAGE}/"], capture_output=True, text=True,
                           check=True).stdout.split()
    return {Path(n).stem: subprocess.run(["git", "show", f"{commit}:{n}"], capture_output=True, text=True,
                                         check=True).stdout
            for n in names if n.endswith(".py") and not n.endswith("__main__.py")}


def imports(text: str, modules: set[str]) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(PACKAGE + "."):
            found.add(node.module.split(".")[1])
    return (found & modules) - {"__init__"}


def main(commit: str | None) -> None:
    texts = sources(commit)
    modules = set(texts)
    graph = {m: imports(t, modules) - {m} for m, t in texts.items()}
    layer: dict[str, int] = {}
    visiting: list[str] = []
    cycles = []

    def depth(m: str) -> int:
        if m in layer:
            return layer[m]
        if m in visiting:
            cycles.append(visiting[visiting.index(m):] + [m])
            return 0
        visiting.append(m)
        layer[m] = 1 + max((depth(d) for d in graph[m]), default=0)
        visiting.pop()
        return layer[m]

    for m in sorted(modules):
        depth(m)
    sizes = {m: len(t.splitlines()) for m, t in texts.items()}
    print(f"{len(modules)} modules in {max(layer.values())} layers; cycles: {cycles or 'none'}")
    for level in range(1, max(layer.values()) + 1):
        names = sorted(m for m in modules if layer[m] == level)
        print(f"  {level:2d}: " + ", ".join(f"{m} ({sizes[m]})" for m in names))
    largest = sorted(sizes, key=sizes.get, reverse=True)[:6]
    print("largest: " + ", ".join(f"{m} {sizes[m]}" for m in largest))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
