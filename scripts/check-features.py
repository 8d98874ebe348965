#!/usr/bin/env python3
"""Fails when the Python extension's dependency graph and the root's resolve shared crates apart.

crates/python is its own workspace (it links against libpython) but shares the root's target
directory, so its release build reuses the main job's build of burn, faer and clarabel only if
every crate they share resolves to the same version and the same features in both graphs. A
single differing feature (numpy turning on `default` in ndarray, say) changes the fingerprint of
everything above it and costs CI a second release build of burn (~15 min on 2 cores). Each
Cargo.toml pins the other's features with a few unused dependencies; this check, run by .ci/run
before anything is built, says which crate drifted when one of them changes.

Usage: python3 scripts/check-features.py   (from the repository root; needs only cargo)
"""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def resolved(manifest_dir: Path) -> dict[str, set[str]]:
    """`name version` -> features, for every registry crate the build of `manifest_dir` uses.

    Path crates (ours) are left out: they are rebuilt in either graph and are cheap.
    """
    out = subprocess.run(
        ["cargo", "tree", "--locked", "-e", "normal,build,dev", "--prefix", "none",
         "--format", "{p}|{f}"],
        cwd=manifest_dir, check=True, capture_output=True, text=True,
    ).stdout
    graph: dict[str, set[str]] = {}
    for line in out.splitlines():
        package, _, features = line.removesuffix(" (*)").partition("|")
        if "(/" in package:
            continue
        name_version = " ".join(package.split()[:2])
        graph.setdefault(name_version, set()).update(f for f in features.split(",") if f)
    return graph


def versions(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Crate name -> the versions of it in the graph (a graph may hold several)."""
    by_name: dict[str, set[str]] = {}
    for name_version in graph:
        name, version = name_version.split()
        by_name.setdefault(name, set()).add(version)
    return by_name


def main() -> int:
    root = resolved(ROOT)
    python = resolved(ROOT / "crates" / "python")
    root_versions, python_versions = versions(root), versions(python)
    problems = []
    for name in sorted(root_versions.keys() & python_versions.keys()):
        # A version only one graph holds is harmless (an extra dependency of one side); one
        # version in place of another means the two Cargo.lock files resolved apart.
        if root_versions[name] - python_versions[name] and \
                python_versions[name] - root_versions[name]:
            problems.append(f"{name}: root resolves {sorted(root_versions[name])}, "
                            f"crates/python {sorted(python_versions[name])} (Cargo.lock)")
    shared = sorted(root.keys() & python.keys())
    for name_version in shared:
        r, p = root[name_version], python[name_version]
        if r != p:
            problems.append(f"{name_version}: features only in the root graph {sorted(r - p)}, "
                            f"only in crates/python's {sorted(p - r)}")
    if problems:
        print("crates/python and the root workspace resolve shared crates differently, so the "
              "extension's release build would not reuse the main job's:", file=sys.stderr)
        for problem in problems:
            print(f"  {problem}", file=sys.stderr)
        print("pin the missing features with an unused dependency on the side that lacks them "
              "(see the comments in both Cargo.toml files); align versions with "
              "`cargo update --precise`", file=sys.stderr)
        return 1
    print(f"crates/python shares {len(shared)} registry crates with the root graph, "
          "all with the same versions and features")
    return 0


if __name__ == "__main__":
    sys.exit(main())
