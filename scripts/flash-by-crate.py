#!/usr/bin/env python3
"""Flash of an embedded ELF by crate: the sizes of its code and read-only symbols
(`llvm-nm --print-size`, types t/T/r/R), grouped by the first path segment of the demangled name
(`firmware_f32::..`, `libm::..`, `core::..`; `<T as Trait>::f` goes to T's crate). Generic code is
counted in the crate whose name it carries (a nalgebra method monomorphised for the core is
"nalgebra"). Unnamed or C symbols go to "other". docs/embedded.md quotes its output.

Usage: scripts/flash-by-crate.py ELF
"""
import re
import subprocess
import sys


def crate_of(name: str) -> str:
    name = name.lstrip("<&* ")
    name = re.sub(r"^(dyn |mut |const )", "", name)
    m = re.match(r"([A-Za-z_][A-Za-z0-9_]*)::", name)
    if m:
        return m.group(1)
    if name.startswith("__aeabi") or name.startswith("__") and "float" in name:
        return "compiler_builtins"
    return "other"


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = subprocess.run(
        ["llvm-nm", "--print-size", "--size-sort", "--demangle", "-t", "d", sys.argv[1]],
        check=True, capture_output=True, text=True,
    ).stdout
    sizes: dict = {}
    total = 0
    for line in out.splitlines():
        parts = line.split(None, 3)
        if len(parts) != 4 or parts[2] not in "tTrR":
            continue
        size = int(parts[1])
        crate = crate_of(parts[3])
        sizes[crate] = sizes.get(crate, 0) + size
        total += size
    for crate, size in sorted(sizes.items(), key=lambda kv: -kv[1]):
        print(f"{size:>9} {crate}")
    print(f"{total:>9} total (named code + read-only symbols)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
