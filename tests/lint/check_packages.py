#!/usr/bin/python3
"""Checks that setup.sh installs everything the build, the tests and the lint use.

The build writes what it found (compiler, build tools, every library's package files, the
programs the tests and the lint run) into BUILD_DIR/found-dependencies.txt; the Python modules
the figure scripts import are asked of /usr/bin/python3 here. Each path must belong to a Debian
package that setup.sh lists, or that a listed package depends on directly (g++ brings g++-12);
a machine that happens to have a tool installed by hand would otherwise hide the gap until CI.

Usage: check_packages.py SETUP_SH BUILD_DIR
"""
import os
import re
import subprocess
import sys

MODULES = ["matplotlib", "numpy"]  # imported by io/plots/*.py


def listed_packages(setup):
    text = open(setup).read()
    m = re.search(r"^PACKAGES=\((.*?)^\)", text, re.S | re.M)
    if not m:
        sys.exit(f"{setup}: no PACKAGES=( ... ) list")
    words = []
    for line in m.group(1).splitlines():
        words += line.split("#", 1)[0].split()
    return set(words)


def owner(path):
    """The package that owns path (or the file it links to), or None."""
    for p in (path, os.path.realpath(path)):
        r = subprocess.run(["dpkg-query", "-S", p], capture_output=True, text=True)
        if r.returncode == 0:
            line = r.stdout.splitlines()[0]
            return line.rsplit(": ", 1)[0].split(",")[0].strip().split(":")[0]
    return None


def depends(package):
    r = subprocess.run(["dpkg-query", "-W", "-f=${Depends}, ${Pre-Depends}", package], capture_output=True, text=True)
    names = set()
    for alternative in r.stdout.split(","):
        for name in alternative.split("|"):
            name = name.strip().split(" ")[0].split(":")[0]
            if name:
                names.add(name)
    return names


def main(args):
    if len(args) != 2:
        print(__doc__)
        return 2
    setup, build = args
    listed = listed_packages(setup)
    found = []
    with open(os.path.join(build, "found-dependencies.txt")) as f:
        for line in f:
            what, _, path = line.strip().partition(" ")
            if path:
                found.append((what, path))
    for module in MODULES:
        r = subprocess.run(["/usr/bin/python3", "-c", f"import {module}; print({module}.__file__)"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(f"python module {module}: not importable by /usr/bin/python3")
            return 1
        found.append((f"python3 module {module}", r.stdout.strip()))
    provided = {}
    for p in listed:
        for d in depends(p):
            provided.setdefault(d, p)
    problems = 0
    for what, path in found:
        if not os.path.exists(path):
            print(f"{what}: {path} does not exist")
            problems += 1
            continue
        pkg = owner(path)
        if pkg is None:
            print(f"{what}: {path} belongs to no Debian package (installed by hand?)")
            problems += 1
        elif pkg in listed:
            print(f"{what}: {path} from {pkg}")
        elif pkg in provided:
            print(f"{what}: {path} from {pkg} (a dependency of {provided[pkg]})")
        else:
            print(f"{what}: {path} from {pkg}, which setup.sh does not list: add it to PACKAGES")
            problems += 1
    print(f"packages: {len(found)} dependencies checked against {len(listed)} listed packages, {problems} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
