#!/usr/bin/python3
"""clang-tidy over every translation unit of the libraries, the program and the benchmarks
(engine/, rt/, io/, bench/), with the checks of .clang-tidy (warnings are errors), once per CI
run (the lint preset). io's library and the program are unity builds (io/CMakeLists.txt): their
translation units are the generated Unity/*.cxx files, each including its sources, whose
diagnostics .clang-tidy's HeaderFilterRegex reports; every other source is its own unit. The tests are left out to keep CI within its time: they are formatted,
compiled with every warning as an error and run under ASan, UBSan and TSan. Prints how long it took and how
many suppressions the sources hold; each must read NOLINT(check-name) followed by its reason
on the same line.

Usage: run_clang_tidy.py SOURCE_DIR BUILD_DIR
"""
import os
import re
import subprocess
import sys
import time

NOLINT = re.compile(r"NOLINT(NEXTLINE|BEGIN|END)?(\([^)]*\))?(.*)")


def suppressions(source):
    found = []
    bad = []
    for top in ("engine", "rt", "io", "bench", "tests"):
        for dirpath, _, files in os.walk(os.path.join(source, top)):
            for f in files:
                if not f.endswith((".h", ".cpp")):
                    continue
                path = os.path.join(dirpath, f)
                with open(path, encoding="utf-8") as fh:
                    for number, line in enumerate(fh, start=1):
                        m = NOLINT.search(line)
                        if not m:
                            continue
                        where = f"{os.path.relpath(path, source)}:{number}"
                        found.append(where)
                        checks, reason = m.group(2), m.group(3).strip(" :)/")
                        if not checks or "*" in checks or len(reason.split()) < 2:
                            bad.append(f"{where}: a suppression needs NOLINT(check-name) and a reason: {line.strip()}")
    return found, bad


def main(args):
    if len(args) != 2:
        print(__doc__)
        return 2
    source, build = (os.path.realpath(a) for a in args)
    start = time.monotonic()
    regex = "^(" + re.escape(source) + "/(engine|rt|io|bench)/|" + re.escape(build) + "/io/CMakeFiles/[^/]+/Unity/)"
    r = subprocess.run(["run-clang-tidy", "-p", build, "-j", str(os.cpu_count() or 2), "-quiet", regex],
                       capture_output=True, text=True)
    elapsed = time.monotonic() - start
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", l) for l in r.stdout.splitlines() + r.stderr.splitlines()]  # no colours
    found = [l for l in lines if re.search(r": (warning|error): ", l)]
    # A unity file is nothing but the #include of its sources: that is what it is for.
    unity = re.compile("^" + re.escape(build) + r"/io/CMakeFiles/[^/]+/Unity/[^:]+:[0-9:]+ .*\[bugprone-suspicious-include")
    diagnostics = [l for l in found if not unity.search(l)]
    explained = len(found) > len(diagnostics)  # run-clang-tidy's non-zero exit for those alone
    for l in sorted(set(diagnostics)):
        print(l)
    units = len([l for l in r.stdout.splitlines() if l.startswith("clang-tidy") or "clang-tidy-14" in l])
    found, bad = suppressions(source)
    for b in bad:
        print(b)
    print(f"clang-tidy: {len(set(diagnostics))} diagnostics in {elapsed:.0f} s; "
          f"{len(found)} NOLINT suppressions in the sources")
    failed = r.returncode != 0 and not explained
    if failed and not diagnostics:
        print(r.stdout[-3000:], r.stderr[-3000:])
    return 1 if failed or diagnostics or bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
