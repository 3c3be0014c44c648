#!/usr/bin/env python3
"""Checks that every library folder includes only from the folders below it.

The allowed directions are the table in docs/architecture.md ("Folders, libraries and what
each may use"); CMake's link lines enforce the same for symbols, this enforces it for
headers (a header-only include needs no link line, so the linker cannot catch it).
Usage: scripts/check_layout.py [REPO_ROOT]; exits 1 naming each offending include.
"""
import pathlib
import re
import sys

# folder -> the project folders its sources may include from (besides itself).
ALLOWED = {
    "proto": set(),
    "common": {"proto"},
    "env_spec": {"common", "proto"},
    "envs": {"env_spec", "common", "proto"},
    "collect": {"envs", "env_spec", "common", "proto"},
    "replay": {"common", "proto"},
    "learner": {"replay", "env_spec", "common", "proto"},
    "train": {"learner", "replay", "envs", "env_spec", "common", "proto"},
    "actor": {"envs", "env_spec", "common", "proto"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"/]+)/')


def main() -> int:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    problems = []
    for folder, allowed in ALLOWED.items():
        for path in sorted((root / folder).rglob("*")):
            if path.suffix not in (".h", ".cc"):
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) != folder and m.group(1) not in allowed and (root / m.group(1)).is_dir():
                    problems.append(f"{path.relative_to(root)}:{number}: {folder}/ may not include "
                                    f"{m.group(1)}/ ({line.strip()})")
    for p in problems:
        print(p)
    if problems:
        print(f"check_layout: {len(problems)} include(s) against the dependency direction")
        return 1
    print("check_layout: every include follows the dependency direction")
    return 0


if __name__ == "__main__":
    sys.exit(main())
