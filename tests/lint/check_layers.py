#!/usr/bin/python3
"""Checks which project headers each layer includes.

The build already refuses an include of a library the layer does not link (each library sees
only its dependencies' headers). This check is finer: rt links control for the signal
vocabulary and the control-law interface, and must not name a particular controller, so it
may include only ehlc/control/law.h and ehlc/control/signals.h of it.

Usage: check_layers.py SOURCE_DIR
"""
import os
import re
import sys

ALLOWED = {
    "engine/numeric": ["numeric/"],
    "engine/fuzzy": ["fuzzy/", "numeric/"],
    "engine/plant": ["plant/", "numeric/"],
    "engine/control": ["control/", "fuzzy/", "numeric/"],
    "engine/training": ["training/", "control/", "plant/", "fuzzy/", "numeric/"],
    "rt": ["rt/", "control/law.h", "control/signals.h"],
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"ehlc/([^"]+)"')


def main(args):
    if len(args) != 1:
        print(__doc__)
        return 2
    root = args[0]
    problems = 0
    files = 0
    for layer, allowed in ALLOWED.items():
        for dirpath, _, names in os.walk(os.path.join(root, layer)):
            for name in sorted(names):
                if not name.endswith((".h", ".cpp")):
                    continue
                files += 1
                path = os.path.join(dirpath, name)
                with open(path, encoding="utf-8") as f:
                    for number, line in enumerate(f, start=1):
                        m = INCLUDE.match(line)
                        if m and not any(m.group(1).startswith(a) for a in allowed):
                            print(f"{os.path.relpath(path, root)}:{number}: {layer} may not include ehlc/{m.group(1)}")
                            problems += 1
    print(f"layers: {files} files, {problems} includes across the layers")
    return 1 if problems or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
