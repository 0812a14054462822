#!/usr/bin/python3
"""Checks which project headers each layer, and each of io's rooms, includes.

The build already refuses an include of a library the layer does not link (each library sees
only its dependencies' headers). This check is finer, and it holds the table of io's rooms
(docs/architecture.md) in one place:
- rt links control for the signal vocabulary and the control-law interface, and must not name a
  particular controller, so it may include only ehlc/control/law.h and ehlc/control/signals.h;
- each io room may include the engine, rt, and the rooms below it in ROOMS; no other room (so
  there is no cycle between them), and a relative path never leaves its own layer (another
  room's public headers by their ehlc/ path, its private ones not at all); <dds/dds.h> and the DDS types generated from idl/ ("ehlc.h") only in the rooms
  of DDS_ROOMS; the compiled-in defaults (GENERATED) only where they are read; <CLI/CLI.hpp>
  only in the command line.

Usage: check_layers.py SOURCE_DIR
       check_layers.py --self-test     show that a wrong include is caught, one of each kind
"""
import os
import re
import shutil
import sys
import tempfile

ENGINE = ["numeric/", "fuzzy/", "plant/", "control/", "training/"]
ALLOWED = {
    "engine/numeric": ["numeric/"],
    "engine/fuzzy": ["fuzzy/", "numeric/"],
    "engine/plant": ["plant/", "numeric/"],
    "engine/control": ["control/", "fuzzy/", "numeric/"],
    "engine/training": ["training/", "control/", "plant/", "fuzzy/", "numeric/"],
    "rt": ["rt/", "control/law.h", "control/signals.h"],
}
# io's rooms, each with the rooms it may include (besides itself, the engine and rt).
ROOMS = {
    "base": [],
    "files": ["base"],
    "rig": ["files", "base"],
    "dds": ["files", "base"],
    "experiments": ["rig", "files", "base"],
    "nodes": ["experiments", "dds", "rig", "files", "base"],
    "service": ["nodes", "experiments", "dds", "rig", "files", "base"],
    "tools": ["nodes", "experiments", "dds", "rig", "files", "base"],
    "cli": ["service", "tools", "nodes", "experiments", "dds", "rig", "files", "base"],
}
DDS_ROOMS = {"dds", "nodes", "service", "tools", "cli"}
GENERATED = {"embedded_dds.h": {"dds"}, "embedded_scenarios.h": {"files", "experiments", "cli"}}
for room, below in ROOMS.items():
    ALLOWED["io/" + room] = ENGINE + ["rt/", "io/" + room + "/"] + ["io/" + b + "/" for b in below]
INCLUDE = re.compile(r'^\s*#\s*include\s+["<]([^">]+)[">]')


def problems_of(root):
    """(files checked, [problem lines])"""
    problems = []
    files = 0
    for layer, allowed in ALLOWED.items():
        room = layer[3:] if layer.startswith("io/") else None
        for dirpath, _, names in os.walk(os.path.join(root, layer)):
            for name in sorted(names):
                if not name.endswith((".h", ".cpp")):
                    continue
                files += 1
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8") as f:
                    for number, line in enumerate(f, start=1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        header = m.group(1)
                        if header == "ehlc.h":  # the DDS types generated from idl/
                            if room not in DDS_ROOMS:
                                problems.append(f"{rel}:{number}: {layer} may not include the DDS types ({header})")
                        elif header in GENERATED:
                            if room not in GENERATED[header]:
                                problems.append(f"{rel}:{number}: {layer} may not include {header}")
                        elif "../" in header:
                            target = os.path.relpath(os.path.normpath(os.path.join(dirpath, header)), root)
                            owner = next((l for l in ALLOWED if target.startswith(l + os.sep)), None)
                            if owner is not None and owner != layer:  # another layer's, its private files too
                                problems.append(f"{rel}:{number}: {layer} may not include {header} ({target}): "
                                                "another layer's file by a relative path")
                        elif header.startswith("ehlc/"):
                            inner = header[len("ehlc/"):]
                            if not any(inner.startswith(a) for a in allowed):
                                problems.append(f"{rel}:{number}: {layer} may not include {header}")
                        elif header.startswith("dds/") and (room is None or room not in DDS_ROOMS):
                            problems.append(f"{rel}:{number}: {layer} may not include <{header}> (only {', '.join(sorted(DDS_ROOMS))})")
                        elif header.startswith("CLI/") and room != "cli":
                            problems.append(f"{rel}:{number}: {layer} may not include <{header}> (only io/cli)")
    return files, problems


def self_test():
    """Each kind of wrong include, planted in a copy of a tiny tree, must be reported."""
    cases = [
        ("io/base/src/a.cpp", '#include "ehlc/io/files/names.h"\n', "io/base may not include ehlc/io/files/names.h"),
        ("io/files/src/a.cpp", '#include "ehlc/io/rig/local_run.h"\n', "io/files may not include ehlc/io/rig/local_run.h"),
        ("io/experiments/include/ehlc/io/experiments/a.h", '#include "ehlc/io/nodes/controller_node.h"\n',
         "io/experiments may not include ehlc/io/nodes/controller_node.h"),
        ("io/rig/src/a.cpp", "#include <dds/dds.h>\n", "io/rig may not include <dds/dds.h>"),
        ("io/experiments/src/a.cpp", '#include "ehlc.h"\n', "io/experiments may not include the DDS types"),
        ("io/files/src/a.cpp", '#include "embedded_dds.h"\n', "io/files may not include embedded_dds.h"),
        ("io/experiments/src/a.cpp", '#include "../../nodes/src/b.cpp"\n',
         "io/experiments may not include ../../nodes/src/b.cpp"),
        ("io/tools/src/a.cpp", '#include "../../experiments/src/c.h"\n',
         "io/tools may not include ../../experiments/src/c.h"),
        ("io/tools/src/a.cpp", "#include <CLI/CLI.hpp>\n", "io/tools may not include <CLI/CLI.hpp>"),
        ("rt/src/a.cpp", '#include "ehlc/control/compensation.h"\n', "rt may not include ehlc/control/compensation.h"),
    ]
    good = [("io/nodes/src/b.cpp", '#include "ehlc/io/experiments/experiment.h"\n#include <dds/dds.h>\n'
             '#include "ehlc.h"\n#include "../src/c.h"\n'),
            ("io/nodes/src/c.h", ''),
            ("io/experiments/src/c.h", '#include "embedded_scenarios.h"\n'),
            ("io/cli/b.cpp", '#include "ehlc/io/tools/doctor.h"\n#include <CLI/CLI.hpp>\n')]
    failed = 0
    for path, text, expected in cases:
        root = tempfile.mkdtemp()
        try:
            for p, t in good + [(path, text)]:
                os.makedirs(os.path.join(root, os.path.dirname(p)), exist_ok=True)
                with open(os.path.join(root, p), "w") as f:
                    f.write(t)
            _, problems = problems_of(root)
            if len(problems) != 1 or expected not in problems[0]:
                print(f"self-test: {path} with {text.strip()}: expected '{expected}', got {problems}")
                failed += 1
        finally:
            shutil.rmtree(root)
    print(f"layers self-test: {len(cases)} wrong includes, {failed} not caught")
    return 1 if failed else 0


def main(args):
    if args == ["--self-test"]:
        return self_test()
    if len(args) != 1:
        print(__doc__)
        return 2
    files, problems = problems_of(args[0])
    for p in problems:
        print(p)
    print(f"layers: {files} files, {len(problems)} includes across the layers")
    return 1 if problems or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
