"""Write a pip constraints file that freezes Ray and everything Ray depends on.

Run inside the base image before installing auv_ray: the image's Ray was installed against a
compiled set of versions, and `pip install -c <this file> ...` keeps auv_ray's own requirements
from upgrading or downgrading any of them. Only distributions that are actually installed are
pinned; a package Ray could use but the image lacks stays free.

Usage: python ray_constraints.py [--root ray] > constraints.txt
"""

from __future__ import annotations

import argparse
import sys
from collections import deque
from importlib import metadata

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name


def _installed_versions() -> dict[str, tuple[str, metadata.Distribution]]:
    """Map canonical name -> (version, distribution) for everything importable here."""
    installed: dict[str, tuple[str, metadata.Distribution]] = {}
    for dist in metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            installed.setdefault(canonicalize_name(name), (dist.version, dist))
    return installed


def _requirements(dist: metadata.Distribution, extras: set[str]) -> list[Requirement]:
    """The requirements of `dist` that apply on this interpreter with the given extras."""
    applicable = []
    for line in dist.requires or []:
        requirement = Requirement(line)
        if requirement.marker is None:
            applicable.append(requirement)
            continue
        for extra in extras | {""}:
            if requirement.marker.evaluate({"extra": extra}):
                applicable.append(requirement)
                break
    return applicable


def pinned_closure(root: str = "ray") -> dict[str, str]:
    """Installed versions of `root` (with all its extras) and of its transitive requirements.

    Raises:
        LookupError: `root` is not installed in this environment.
    """
    installed = _installed_versions()
    root_key = canonicalize_name(root)
    if root_key not in installed:
        raise LookupError(f"{root!r} is not installed in {sys.prefix}; nothing to constrain")
    root_dist = installed[root_key][1]
    root_extras = set(root_dist.metadata.get_all("Provides-Extra") or [])

    pins: dict[str, str] = {}
    queue: deque[tuple[str, set[str]]] = deque([(root_key, root_extras)])
    seen: set[tuple[str, frozenset[str]]] = set()
    while queue:
        key, extras = queue.popleft()
        if (key, frozenset(extras)) in seen or key not in installed:
            continue
        seen.add((key, frozenset(extras)))
        version, dist = installed[key]
        pins[key] = version
        for requirement in _requirements(dist, extras):
            queue.append((canonicalize_name(requirement.name), set(requirement.extras)))
    return pins


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default="ray", help="distribution whose closure to pin")
    args = parser.parse_args(argv)
    try:
        pins = pinned_closure(args.root)
    except LookupError as error:
        parser.exit(2, f"ray_constraints.py: {error}\n")
    sys.stdout.write("".join(f"{name}=={version}\n" for name, version in sorted(pins.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
