#!/usr/bin/env python3
"""Flash of an embedded ELF by crate: the sizes of its code and read-only symbols
(`llvm-nm --print-size`, types t/T/r/R), grouped by the first path segment of the demangled name
(`firmware_f32::..`, `libm::..`, `core::..`; `<T as Trait>::f` goes to T's crate). Generic code is
counted in the crate whose name it carries (a nalgebra method monomorphised for the core is
"nalgebra"). Unnamed or C symbols go to "other". docs/embedded.md quotes its output.

With `--by-source` it splits `.text` by where each instruction's code was written instead: the
innermost inline frame (`llvm-addr2line -i` on every instruction of `llvm-objdump -d`) that lies
in the core's source (`firmware/src/MODULE/..`, grouped by its top-level module) or the
example's; code of no such frame goes to the crate of its innermost frame (libm,
compiler_builtins, ..). Under whole-program LTO (the `embedded` profile) most of the core is
inlined into the example's functions, so the symbol split above says little there; this one
counts nalgebra and `core` code inlined into a core function as that function's module.

Usage: scripts/flash-by-crate.py [--by-source] ELF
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


def source_group(loc: str):
    """The group of a `file:line` of the core or the example, else None."""
    path = loc.split(":")[0]
    if "embedded_flight" in path:
        return "example " + path.rsplit("/", 1)[-1]
    if "/firmware/" in path and "/src/" in path:
        module = path.split("/src/", 1)[1]
        return "core " + (module.split("/", 1)[0] if "/" in module else module)
    return None


def by_source(elf: str) -> int:
    dis = subprocess.run(["llvm-objdump", "-d", elf], check=True, capture_output=True,
                         text=True).stdout
    addrs = sorted({int(m.group(1), 16) for m in re.finditer(r"^\s+([0-9a-f]+):\s", dis, re.M)})
    out = subprocess.run(["llvm-addr2line", "-e", elf, "-f", "-i", "-C", "-a"],
                         input="".join(f"{a:#x}\n" for a in addrs), check=True,
                         capture_output=True, text=True).stdout.splitlines()
    chains: dict = {}
    addr = None
    i = 0
    while i < len(out):
        if out[i].startswith("0x"):
            addr = int(out[i], 16)
            chains[addr] = []
            i += 1
            continue
        chains[addr].append((out[i], out[i + 1] if i + 1 < len(out) else "?"))
        i += 2
    sizes: dict = {}
    for j, a in enumerate(addrs):
        # An instruction's size is the gap to the next one (a literal pool after the last
        # instruction of a function counts with it; gaps over 8 bytes count 4).
        size = addrs[j + 1] - a if j + 1 < len(addrs) else 2
        size = size if size <= 8 else 4
        chain = chains.get(a, [])
        group = next((g for g in (source_group(loc) for _, loc in chain) if g), None)
        if group is None:
            fn, loc = chain[-1] if chain else ("?", "?")
            if "libm" in loc or fn.startswith("libm::"):
                group = "libm"
            elif "compiler-builtins" in loc or "compiler_builtins" in fn:
                group = "compiler_builtins"
            else:
                group = "other " + crate_of(fn)
        sizes[group] = sizes.get(group, 0) + size
    totals: dict = {}
    for group, size in sizes.items():
        key = group.split(" ", 1)[0]
        totals[key] = totals.get(key, 0) + size
    for key, size in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"{size:>9} {key}")
    print(f"{sum(totals.values()):>9} total .text (by source)")
    print()
    for group, size in sorted(sizes.items(), key=lambda kv: -kv[1]):
        if group.startswith(("core ", "example ")):
            print(f"{size:>9} {group}")
    return 0


def main() -> int:
    args = sys.argv[1:]
    if args[:1] == ["--by-source"] and len(args) == 2:
        return by_source(args[1])
    if len(args) != 1:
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
