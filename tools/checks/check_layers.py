#!/usr/bin/env python3
"""Checks the include graph of imurt's components against their declared links (docs/architecture.md, "Layers").

usage: check_layers.py SOURCE_DIR COMPONENTS_FILE

COMPONENTS_FILE is written by CMake's imurt_check_layers(): one line per component, name|layer|folder|deps (deps
comma-separated, imurt::<name> for project components). For every component it checks:
  1. each #include "imurt/<x>/..." of its sources and headers names the component itself or one it links directly
     (no reaching through another component's link);
  2. each project component it links is included by at least one of its files (no component links what it does
     not include);
  3. its folder, include path and CMake name agree: <layer>/<name>/include/imurt/<name>/ (core: imurt/core/);
  4. the project links form no cycle.
The layer order itself (which layer may link which) is the CMake assertion's (imurt_check_layers in
cmake/ImurtHelpers.cmake): with 1., an include that crosses a layer needs a link the configure refuses.
Prints one line per violation, naming the file and the include, and exits 1 if there is any.
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"imurt/([a-z_0-9]+)/[^"]+"', re.M)


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    src, listing = argv[1], argv[2]
    comps = {}
    with open(listing, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            parts = line.split("|")
            if len(parts) != 4:
                print(f"{listing}:{n}: expected name|layer|folder|deps, got {line!r}", file=sys.stderr)
                return 2
            name, layer, folder, deps = parts
            links = {d[len("imurt::"):] for d in deps.split(",") if d.startswith("imurt::")}
            comps[name] = {"layer": layer, "folder": folder, "links": links}
    if not comps:
        print(f"{listing}: no components listed", file=sys.stderr)
        return 2
    errors = []
    for name, c in sorted(comps.items()):
        root = os.path.join(src, c["folder"])
        if os.path.basename(c["folder"]) != name:
            errors.append(f"{c['folder']}: folder name differs from the component name {name!r}")
        inc_dir = os.path.join(root, "include", "imurt", name)
        if not os.path.isdir(inc_dir):
            errors.append(f"{c['folder']}: no include/imurt/{name}/ (include path must match the component name)")
        for other in sorted(c["links"]):
            if other not in comps:
                errors.append(f"{c['folder']}: links imurt::{other}, which is no component")
        used = set()
        for dirpath, _, files in os.walk(root):
            for fn in sorted(files):
                if not fn.endswith((".hpp", ".cpp", ".inl", ".h")):
                    continue
                path = os.path.join(dirpath, fn)
                rel = os.path.relpath(path, src)
                if "/fuzz/" in rel:  # the fuzz target is an executable beside the component
                    continue
                with open(path, encoding="utf-8") as f:
                    text = f.read()
                for m in INCLUDE.finditer(text):
                    target = m.group(1)
                    line = text.count("\n", 0, m.start()) + 1
                    if target == name:
                        continue
                    if target not in comps:
                        errors.append(f"{rel}:{line}: includes imurt/{target}/, which is no component")
                    elif target not in c["links"]:
                        errors.append(f"{rel}:{line}: includes imurt/{target}/ but {name} does not link "
                                      f"imurt::{target} (declare it in {c['folder']}/CMakeLists.txt, if the layers "
                                      f"allow it)")
                    used.add(target)
        for other in sorted(c["links"] - used):
            if other in comps:
                errors.append(f"{c['folder']}/CMakeLists.txt: links imurt::{other} but no file of {name} includes "
                              f"it")
    # cycles over project links
    state = {}

    def visit(n, stack):
        state[n] = 1
        for m in sorted(comps[n]["links"]):
            if m not in comps:
                continue
            if state.get(m) == 1:
                errors.append("link cycle: " + " -> ".join(stack[stack.index(m):] + [m]))
            elif m not in state:
                visit(m, stack + [m])
        state[n] = 2

    for n in sorted(comps):
        if n not in state:
            visit(n, [n])
    for e in errors:
        print(e)
    print(f"check_layers: {len(comps)} components, {len(errors)} violation(s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
