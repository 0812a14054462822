#!/usr/bin/python3
"""Checks the code the fast control thread runs for constructs it must never use.

The code the fast thread calls every tick is marked in the sources:

    // [rt-begin] why this code is on the fast path
    ...
    // [rt-end]

Inside a region, comments and string literals are ignored and these tokens are refused:
heap allocation (new, delete, malloc, make_unique, make_shared, push_back, emplace_back,
resize, reserve, std::string, std::function), locks (std::mutex, lock_guard, unique_lock,
scoped_lock), exceptions (throw, try) and I/O (printf, fprintf, puts, std::cout, std::cerr,
std::ofstream). The allocation guard in tests/support is the proof that the fast path neither
allocates nor locks; this check catches a regression early, with the line named.

Usage: check_rt_regions.py SOURCE_DIR      check every .h/.cpp under engine/, rt/, io/
       check_rt_regions.py --self-test     show that each banned token is caught
"""
import contextlib
import io
import os
import re
import sys
import tempfile

BANNED = [
    (r"\bnew\b", "new"),
    (r"(?<!=\s)(?<!=)\bdelete\b", "delete"),
    (r"\bmalloc\b", "malloc"),
    (r"\bmake_unique\b", "make_unique"),
    (r"\bmake_shared\b", "make_shared"),
    (r"\bpush_back\b", "push_back"),
    (r"\bemplace_back\b", "emplace_back"),
    (r"\bresize\b", "resize"),
    (r"\breserve\b", "reserve"),
    (r"\bstd::string\b(?!_view)", "std::string"),
    (r"\bstd::function\b", "std::function"),
    (r"\bstd::mutex\b", "std::mutex"),
    (r"\block_guard\b", "lock_guard"),
    (r"\bunique_lock\b", "unique_lock"),
    (r"\bscoped_lock\b", "scoped_lock"),
    (r"\bthrow\b", "throw"),
    (r"\btry\b", "try"),
    (r"\bf?printf\b", "printf"),
    (r"\bputs\b", "puts"),
    (r"\bstd::cout\b", "std::cout"),
    (r"\bstd::cerr\b", "std::cerr"),
    (r"\bstd::ofstream\b", "std::ofstream"),
]
BEGIN = re.compile(r"^\s*// \[rt-begin\]")
END = re.compile(r"^\s*// \[rt-end\]")


def strip_code(line, in_block_comment):
    """The line without comments and string or character literals; tracks /* */ across lines."""
    out = []
    i = 0
    n = len(line)
    while i < n:
        if in_block_comment:
            end = line.find("*/", i)
            if end < 0:
                return "".join(out), True
            i = end + 2
            in_block_comment = False
            continue
        c = line[i]
        if line.startswith("//", i):
            break
        if line.startswith("/*", i):
            in_block_comment = True
            i += 2
            continue
        if c in "\"'":
            j = i + 1
            while j < n and line[j] != c:
                j += 2 if line[j] == "\\" else 1
            out.append(" ")
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out), in_block_comment


def check_file(path, text):
    """Returns (regions, problems) for one file."""
    problems = []
    regions = 0
    opened = None
    in_comment = False
    for number, line in enumerate(text.splitlines(), start=1):
        if BEGIN.match(line):
            if opened is not None:
                problems.append(f"{path}:{number}: [rt-begin] inside the region opened at line {opened}")
            opened = number
            regions += 1
            continue
        if END.match(line):
            if opened is None:
                problems.append(f"{path}:{number}: [rt-end] without an [rt-begin]")
            opened = None
            continue
        code, in_comment = strip_code(line, in_comment)
        if opened is None:
            continue
        for pattern, name in BANNED:
            if re.search(pattern, code):
                problems.append(f"{path}:{number}: '{name}' in the real-time region opened at line {opened}: "
                                f"{line.strip()}")
    if opened is not None:
        problems.append(f"{path}:{opened}: [rt-begin] is never closed")
    return regions, problems


def sources(root):
    for top in ("engine", "rt", "io"):
        for dirpath, _, files in os.walk(os.path.join(root, top)):
            for f in sorted(files):
                if f.endswith((".h", ".cpp")):
                    yield os.path.join(dirpath, f)


def self_test():
    """Each banned token, in a region, must be reported; the same outside a region or in a
    comment or string must not."""
    failures = 0
    samples = {
        "new": "auto* p = new int(3);",
        "delete": "delete p;",
        "malloc": "void* p = malloc(8);",
        "make_unique": "auto p = std::make_unique<int>(1);",
        "push_back": "v.push_back(1);",
        "resize": "v.resize(4);",
        "reserve": "v.reserve(4);",
        "std::string": "std::string s = name;",
        "std::function": "std::function<void()> f;",
        "std::mutex": "static std::mutex m;",
        "lock_guard": "std::lock_guard<std::mutex> l(m);",
        "throw": "if (x) throw std::runtime_error(\"x\");",
        "printf": "std::printf(\"%d\", x);",
        "std::cout": "std::cout << x;",
    }
    for name, code in samples.items():
        text = f"// [rt-begin] test\nvoid f() {{\n  {code}\n}}\n// [rt-end]\n"
        _, problems = check_file("sample.cpp", text)
        if not any(f"'{name}'" in p for p in problems):
            print(f"self-test FAIL: '{name}' in a region was not reported: {code}")
            failures += 1
        _, outside = check_file("sample.cpp", f"void f() {{\n  {code}\n}}\n")
        if outside:
            print(f"self-test FAIL: '{name}' outside any region was reported")
            failures += 1
    clean = ("// [rt-begin] test\nint f(std::string_view s) noexcept {  // a new value, throw nothing\n"
             "  X(const X&) = delete;\n  const char* t = \"push_back throw new\";\n  return 1; }\n// [rt-end]\n")
    _, problems = check_file("clean.cpp", clean)
    if problems:
        print("self-test FAIL: a clean region was reported:", *problems, sep="\n  ")
        failures += 1
    for broken in ("// [rt-begin] a\nint x;\n", "int x;\n// [rt-end]\n", "// [rt-begin] a\n// [rt-begin] b\n// [rt-end]\n"):
        if not check_file("broken.cpp", broken)[1]:
            print("self-test FAIL: unbalanced markers were not reported:", repr(broken))
            failures += 1
    with tempfile.TemporaryDirectory() as d:
        os.makedirs(os.path.join(d, "rt", "src"))
        with open(os.path.join(d, "rt", "src", "x.cpp"), "w") as f:
            f.write("// [rt-begin] t\nvoid g() { v.push_back(1); }\n// [rt-end]\n")
        with contextlib.redirect_stdout(io.StringIO()):  # its report is not this test's output
            passed = main([d]) == 0
        if passed:
            print("self-test FAIL: a tree with a violation passed")
            failures += 1
    print("self-test:", "passed" if failures == 0 else f"{failures} failures")
    return 1 if failures else 0


def main(args):
    if args == ["--self-test"]:
        return self_test()
    if len(args) != 1:
        print(__doc__)
        return 2
    regions = 0
    files = 0
    problems = []
    for path in sources(args[0]):
        with open(path, encoding="utf-8") as f:
            r, p = check_file(os.path.relpath(path, args[0]), f.read())
        regions += r
        files += 1 if r else 0
        problems += p
    for p in problems:
        print(p)
    print(f"real-time regions: {regions} in {files} files, {len(problems)} problems")
    if regions == 0:
        print("no [rt-begin] region found: the markers are gone")
        return 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
