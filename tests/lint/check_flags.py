#!/usr/bin/python3
"""Checks the compiler flags of a build (its compile_commands.json) and of the build files.

Every translation unit of the project is compiled with -ffp-contract=off (no fused
multiply-add, so the command stream is the same bits in every build); none with -ffast-math,
-Ofast, -funsafe-math-optimizations or -march=native, and none of the build files asks for
them. In a sanitizer build (--sanitized) no unit is compiled at -O2 or -O3: the sanitizer
presets keep their own optimisation level.

Usage: check_flags.py SOURCE_DIR BUILD_DIR [--sanitized]
"""
import json
import os
import re
import sys

BANNED = ["-ffast-math", "-Ofast", "-funsafe-math-optimizations", "-march=native", "-mtune=native"]


def main(args):
    if len(args) not in (2, 3) or (len(args) == 3 and args[2] != "--sanitized"):
        print(__doc__)
        return 2
    source, build = (os.path.realpath(a) for a in args[:2])
    sanitized = len(args) == 3
    problems = []
    with open(os.path.join(build, "compile_commands.json")) as f:
        units = json.load(f)
    for u in units:
        flags = u.get("command", " ".join(u.get("arguments", []))).split()
        name = os.path.relpath(u["file"], source)
        if "-ffp-contract=off" not in flags:
            problems.append(f"{name}: compiled without -ffp-contract=off")
        for b in BANNED:
            if b in flags:
                problems.append(f"{name}: compiled with {b}")
        if sanitized:
            for level in ("-O2", "-O3"):
                if level in flags:
                    problems.append(f"{name}: compiled with {level} in a sanitizer build")
    for dirpath, dirs, files in os.walk(source):
        dirs[:] = [d for d in dirs if d not in ("build", ".git", "out")]
        for fname in files:
            if fname == "CMakeLists.txt" or fname == "CMakePresets.json" or fname.endswith(".cmake"):
                path = os.path.join(dirpath, fname)
                with open(path) as f:
                    for number, line in enumerate(f, start=1):
                        code = line.split("#", 1)[0]
                        for b in BANNED:
                            if re.search(re.escape(b) + r"\b", code):
                                problems.append(f"{os.path.relpath(path, source)}:{number}: asks for {b}")
    for p in problems:
        print(p)
    print(f"flags: {len(units)} translation units{' (sanitizer build)' if sanitized else ''}, "
          f"{len(problems)} problems")
    return 1 if problems or not units else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
