#!/usr/bin/python3
"""Checks that no source file of rt/ or io/ is longer than a newcomer can hold in mind.

A file is one concern; at MAX_LINES it has become several, and is split along them (not into
part 1 and part 2 of one). The engine's files are maths and are left to their own measure.

Usage: check_file_size.py SOURCE_DIR
       check_file_size.py --self-test     show that a file one line too long is caught
"""
import os
import sys
import tempfile

MAX_LINES = 600
TOPS = ("rt", "io")


def long_files(root):
    """(files checked, [(path, lines)] of those over MAX_LINES)"""
    checked = 0
    found = []
    for top in TOPS:
        for dirpath, _, names in os.walk(os.path.join(root, top)):
            for name in sorted(names):
                if not name.endswith((".h", ".cpp")):
                    continue
                checked += 1
                path = os.path.join(dirpath, name)
                with open(path, encoding="utf-8") as f:
                    lines = sum(1 for _ in f)
                if lines > MAX_LINES:
                    found.append((os.path.relpath(path, root), lines))
    return checked, found


def self_test():
    with tempfile.TemporaryDirectory() as d:
        os.makedirs(os.path.join(d, "io", "base", "src"))
        with open(os.path.join(d, "io", "base", "src", "fits.cpp"), "w") as f:
            f.write("\n" * MAX_LINES)
        with open(os.path.join(d, "io", "base", "src", "long.cpp"), "w") as f:
            f.write("\n" * (MAX_LINES + 1))
        _, found = long_files(d)
    ok = [p for p, _ in found] == [os.path.join("io", "base", "src", "long.cpp")]
    print("file size self-test:", "passed" if ok else f"FAIL: found {found}")
    return 0 if ok else 1


def main(args):
    if args == ["--self-test"]:
        return self_test()
    if len(args) != 1:
        print(__doc__)
        return 2
    checked, found = long_files(args[0])
    for path, lines in found:
        print(f"{path}: {lines} lines, more than {MAX_LINES}: split it along its concerns")
    print(f"file size: {checked} files of {', '.join(TOPS)}, {len(found)} over {MAX_LINES} lines")
    return 1 if found or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
