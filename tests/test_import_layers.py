"""The import layers, read from the source (imports inside functions included).

    config_rules             the value rules every layer may use; imports nothing of auv_ray
    envs, algorithms         leaves: import only themselves and config_rules (no ray, torch in envs)
    experiments              glue of envs, algorithms and Ray; never evaluation or the tools
    evaluation               checkpoints, rollouts, reports on top of experiments
    interpret                tools that also read evaluation's reports; never a CLI
    CLIs (auv_ray.tune, ...) anything

``auv_ray.envs`` imports neither ray nor torch (a Ray worker or a plain Gymnasium user loads the
env without them), and neither the layers nor the modules import each other in a cycle.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import auv_ray

PACKAGE_ROOT = Path(auv_ray.__file__).parent
PACKAGES = ("envs", "algorithms", "experiments", "evaluation", "interpret")
RULES = "config_rules"  # a module of the top level that is a layer of its own
CLI = "cli"
# Layer -> the auv_ray layers it may import (itself always).
ALLOWED = {
    RULES: set(),
    "auv_ray": {"envs"},
    "envs": {RULES},
    "algorithms": {RULES},
    "experiments": {RULES, "envs", "algorithms"},
    "evaluation": {RULES, "envs", "algorithms", "experiments"},
    "interpret": {RULES, "envs", "algorithms", "experiments", "evaluation"},
    CLI: {RULES, "auv_ray", *PACKAGES},
}
FORBIDDEN_THIRD_PARTY = {"envs": {"ray", "torch"}, RULES: {"ray", "torch", "numpy", "yaml"}}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "auv_ray"
    if parts[1] == RULES:
        return RULES
    return parts[1] if parts[1] in PACKAGES else CLI


def imported_modules(path: Path) -> set[str]:
    """Every absolute module name ``path`` imports, at any depth of its code."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def import_table() -> dict[str, set[str]]:
    return {module_name(p): imported_modules(p) for p in sorted(PACKAGE_ROOT.rglob("*.py"))}


def layer_edges(table: dict[str, set[str]]) -> dict[tuple[str, str], list[str]]:
    """(importing layer, imported layer) -> the module-level imports behind it."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for module, imports in table.items():
        for name in imports:
            if name == "auv_ray" or name.startswith("auv_ray."):
                a, b = layer_of(module), layer_of(name)
                if a != b:
                    edges[(a, b)].append(f"{module} imports {name}")
    return edges


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a node list (first node repeated at the end), or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done

    def visit(node: str, stack: list[str]) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for succ in sorted(graph.get(node, ())):
            if state.get(succ) == 1:
                return stack[stack.index(succ) :] + [succ]
            if succ not in state and (cycle := visit(succ, stack)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node, [])):
            return cycle
    return None


def test_the_parser_sees_imports_inside_functions(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("import os\n\ndef f():\n    from ray.tune import register_env\n")
    assert {"os", "ray.tune", "ray.tune.register_env"} <= imported_modules(source)


def test_the_cycle_finder_finds_a_cycle_and_accepts_a_tree():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_every_layer_imports_only_the_layers_below_it():
    violations = [
        line
        for (a, b), lines in sorted(layer_edges(import_table()).items())
        if b not in ALLOWED[a]
        for line in lines
    ]
    assert not violations, "layer violations:\n" + "\n".join(violations)


def test_envs_import_neither_ray_nor_torch_and_the_rules_nothing_heavy():
    violations = [
        f"{module} imports {name}"
        for module, imports in import_table().items()
        for layer, forbidden in FORBIDDEN_THIRD_PARTY.items()
        if layer_of(module) == layer
        for name in imports
        if name.split(".")[0] in forbidden
    ]
    assert not violations, "\n".join(violations)


def test_no_import_cycles_between_layers_or_between_modules():
    table = import_table()
    layers: dict[str, set[str]] = defaultdict(set)
    for a, b in layer_edges(table):
        layers[a].add(b)
    assert find_cycle(layers) is None
    modules = {
        module: {name for name in imports if name in table and name != module}
        for module, imports in table.items()
    }
    # a module importing its own package (its __init__) is how Python loads it, not a cycle
    for module, imports in modules.items():
        modules[module] = {m for m in imports if not module.startswith(m + ".")}
    assert find_cycle(modules) is None, f"import cycle: {' -> '.join(find_cycle(modules))}"
