#!/usr/bin/env python3
"""The house rules that a compiler does not check, over the C++ sources of a tree.

  1. Direction of includes: core/ includes only core/; control/, vision/, renderer/,
     robot/ and io/ include only core/ and themselves; sim/ includes the libraries (not
     tools/); tools/ and tests/ may include anything.
  2. control/ includes no OpenCV, EGL/GL, Ceres or MuJoCo header; core/ includes nothing
     but the standard library and Eigen.
  3. Public headers (not *_internal.h) keep third-party engines private: no EGL/GL/assimp in renderer/*.h, no
     MuJoCo in robot/*.h, no OpenCV/Ceres in vision/*.h, no yaml-cpp outside io/yaml_util.h
     and .cc files (a header that only writes files must not pull in a YAML parser).
  4. Functions are short: none longer than --max-function-lines (named steps instead).

Usage: check-structure.py [--root DIR] [--max-function-lines N]. Prints one line per
violation (file:line: rule: what) and exits 1 if there is any.
"""
import argparse
import os
import re
import sys

LIBS = ["core", "control", "vision", "renderer", "robot", "io"]
ALLOWED = {lib: {"core", lib} for lib in LIBS}
ALLOWED["core"] = {"core"}
ALLOWED["sim"] = set(LIBS) | {"sim"}
PROJECT_DIRS = set(LIBS) | {"sim", "tools", "tests"}
FORBIDDEN_SYSTEM = {
    "control": r"opencv2/|EGL/|GLES|GL/|ceres/|mujoco|assimp/|png\.h",
    "core": r"opencv2/|EGL/|GLES|GL/|ceres/|mujoco|assimp/|png\.h|yaml-cpp/|nlohmann/|CLI/",
}
FORBIDDEN_PUBLIC = {
    "renderer": r"EGL/|GLES|GL/|assimp/",
    "robot": r"mujoco",
    "vision": r"opencv2/|ceres/",
}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def sources(root):
    for d in sorted(PROJECT_DIRS):
        top = os.path.join(root, d)
        for dirpath, _, files in os.walk(top):
            for f in sorted(files):
                if f.endswith((".h", ".cc", ".hpp", ".cpp")):
                    yield d, os.path.join(dirpath, f)


def check_includes(root, out):
    for d, path in sources(root):
        rel = os.path.relpath(path, root)
        for n, line in enumerate(open(path, encoding="utf-8", errors="replace"), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            kind, inc = m.groups()
            top = inc.split("/")[0]
            if kind == '"' and top in PROJECT_DIRS and d in ALLOWED and top not in ALLOWED[d]:
                out.append(f"{rel}:{n}: include direction: {d}/ may not include {inc}")
            if d in FORBIDDEN_SYSTEM and re.search(FORBIDDEN_SYSTEM[d], inc):
                out.append(f"{rel}:{n}: dependencies: {d}/ may not include {inc}")
            if path.endswith(".h") and not path.endswith("_internal.h"):
                if d in FORBIDDEN_PUBLIC and re.search(FORBIDDEN_PUBLIC[d], inc):
                    out.append(f"{rel}:{n}: public header: {inc} must stay private (pimpl)")
                if inc.startswith("yaml-cpp/") and rel != os.path.join("io", "yaml_util.h"):
                    out.append(f"{rel}:{n}: public header: yaml-cpp only in io/yaml_util.h")


def strip(line):
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])*'", "''", line)
    return re.sub(r"//.*", "", line)


SIGNATURE_END = re.compile(
    r"\)\s*(const)?\s*(noexcept)?\s*(override|final)?\s*(->\s*[\w:<>,\s]+)?\s*(:.*)?$")
NOT_FUNCTION = re.compile(r"^\s*(namespace|struct|class|enum|union|if|for|while|switch|do|else)\b")


def check_functions(root, limit, out):
    """Lengths of function bodies that open at namespace or class scope (heuristic)."""
    for d, path in sources(root):
        if d == "tests" or not path.endswith((".cc", ".cpp")):
            continue
        rel = os.path.relpath(path, root)
        stack, tail = [], ""  # tail: the text since the last ';', '{' or '}' outside bodies
        for n, raw in enumerate(open(path, encoding="utf-8", errors="replace"), 1):
            code = strip(raw).rstrip("\n")
            seg_start = 0
            for i, ch in enumerate(code):
                in_function = any(k == "fn" for k, _, _ in stack)
                if ch == "{":
                    head = (tail + code[seg_start:i]).strip()
                    if not in_function and SIGNATURE_END.search(head) and not NOT_FUNCTION.match(head):
                        names = re.findall(r"([\w:~]+)\s*\(", head)
                        stack.append(("fn", n, names[0] if names else "?"))
                    else:
                        stack.append(("block", n, ""))
                    tail, seg_start = "", i + 1
                elif ch == "}":
                    if stack:
                        kind, start, name = stack.pop()
                        if kind == "fn" and n - start + 1 > limit:
                            out.append(f"{rel}:{start}: function length: {name} has "
                                       f"{n - start + 1} lines (at most {limit})")
                    tail, seg_start = "", i + 1
                elif ch == ";" and not in_function:
                    tail, seg_start = "", i + 1
            if not any(k == "fn" for k, _, _ in stack):
                tail = tail + code[seg_start:] + " "


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."))
    ap.add_argument("--max-function-lines", type=int, default=90)
    a = ap.parse_args()
    out = []
    check_includes(a.root, out)
    check_functions(a.root, a.max_function_lines, out)
    for line in out:
        print(line)
    print(f"check-structure: {len(out)} violation(s)")
    return 1 if out else 0


if __name__ == "__main__":
    sys.exit(main())
