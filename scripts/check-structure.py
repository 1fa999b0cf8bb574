#!/usr/bin/env python3
"""The house rules that a compiler does not check, over the C++ sources of a tree.

  1. Direction of includes (quoted or angled project headers; "../" and "./" segments are
     resolved against the including file's folder as the compiler would, and also from the
     tree's root, so `#include "../sim/x.h"` from a library is caught):
       core/                                     -> core/ only (plus std and Eigen, rule 2)
       control/, vision/, renderer/, robot/, io/ -> core/ and themselves
       sim/                                      -> the libraries and sim/ (never studies/,
                                                    tools/ or tests/)
       studies/                                  -> the libraries, sim/ and studies/
       tools/ (and python/, if it appears)       -> core/, io/, sim/, studies/ and themselves
       tests/                                    -> anything
     Decision on tools/: the command line reaches the libraries only through sim/ and
     studies/ (what a run, a sweep or a study is lives there, once, for every front end);
     core/ is allowed for the vocabulary types (poses, cameras, targets, errors) and io/ for
     file checks and number formatting. A tool that needs control/, vision/, renderer/ or
     robot/ directly is asking for a function that belongs in sim/ or studies/.
  2. Dependencies: core/ includes nothing but the standard library and Eigen; control/
     includes no engine (OpenCV, EGL/GL, Ceres, MuJoCo, assimp, libpng) and no file-format
     library (yaml-cpp, nlohmann/json or any other JSON, TOML).
  3. Public headers (every header not named *_internal.h) keep third-party engines private
     (pimpl): no EGL/GL/assimp in renderer/, no MuJoCo in robot/, no OpenCV/Ceres in
     vision/, no MuJoCo/OpenCV/EGL/GL/Ceres/assimp in sim/ and studies/, no libpng/zlib in
     io/; yaml-cpp appears in no header but io/yaml_util.h (a header that only writes files
     must not pull in a YAML parser).
  4. Private headers are named *_internal.h (a header that only its own library's files and
     tests/ include is a private one, and is named so) and stay private: one is included
     only from its own top folder (and tests/), and never from a public header.
  5. Functions are short: no body longer than --max-function-lines (60 by default; named
     steps instead), in .cc files and in headers, free or member, defined out of line or
     inline in a class body, whatever their qualifiers (const&, &&, noexcept(...), override,
     a trailing return type, a constructor's initialiser list). Lambdas at namespace or class
     scope count as functions; a lambda inside a function counts towards that function.

Usage: check-structure.py [--root DIR] [--max-function-lines N]. Prints one line per
violation (file:line: rule: what) and exits 1 if there is any.
"""
import argparse
import os
import re
import sys

LIBS = ["core", "control", "vision", "renderer", "robot", "io"]
FRONT_ENDS = {"core", "io", "sim", "studies"}  # what tools/ and python/ may reach
ALLOWED = {lib: {"core", lib} for lib in LIBS}
ALLOWED["core"] = {"core"}
ALLOWED["sim"] = set(LIBS) | {"sim"}
ALLOWED["studies"] = set(LIBS) | {"sim", "studies"}
ALLOWED["tools"] = FRONT_ENDS | {"tools"}
ALLOWED["python"] = FRONT_ENDS | {"python"}
PROJECT_DIRS = set(LIBS) | {"sim", "studies", "tools", "python", "tests"}

ENGINES = r"opencv2?/|EGL/|GLES\d*/|GL/|glad/|epoxy/|ceres/|mujoco|assimp/|(^|/)png(conf)?\.h$"
FILE_FORMATS = r"(?i:yaml|nlohmann/|json|toml)"
FORBIDDEN_SYSTEM = {"control": ENGINES + "|" + FILE_FORMATS}
# core/: the standard library (C++ headers have no extension, C headers are listed) and Eigen.
C_HEADERS = {"assert.h", "ctype.h", "errno.h", "float.h", "inttypes.h", "limits.h", "math.h",
             "stddef.h", "stdint.h", "stdio.h", "stdlib.h", "string.h"}
CORE_SYSTEM = re.compile(r"^(Eigen|unsupported/Eigen)(/|$)|^[a-z_]+$")

SIM_ENGINES = r"mujoco|opencv2?/|EGL/|GLES\d*/|GL/|ceres/|assimp/"
FORBIDDEN_PUBLIC = {
    "renderer": r"EGL/|GLES\d*/|GL/|assimp/",
    "robot": r"mujoco",
    "vision": r"opencv2?/|ceres/",
    "sim": SIM_ENGINES,
    "studies": SIM_ENGINES,
    "io": r"(^|/)png(conf)?\.h$|(^|/)z(lib|conf)\.h$",
}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SOURCE_EXT = (".h", ".cc", ".hpp", ".cpp")


def sources(root):
    for d in sorted(PROJECT_DIRS):
        top = os.path.join(root, d)
        for dirpath, dirs, files in os.walk(top):
            dirs.sort()
            for f in sorted(files):
                if f.endswith(SOURCE_EXT):
                    yield d, os.path.join(dirpath, f)


def is_header(path):
    return path.endswith((".h", ".hpp"))


def is_private(path):
    return re.search(r"_internal\.(h|hpp)$", path) is not None


# --- lexing: comments, string and character literals, preprocessor lines --------------------


def lex(text):
    """`text` with comments and the contents of literals (raw strings too) replaced by
    spaces; newlines are kept, so line numbers and columns stay those of the file."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(blank(text[i:j]))
        elif c == '"' and raw_string_prefix(text, i):
            m = re.compile(r'([^ ()\\\t\n]{0,16})\(').match(text, i + 1)
            end = text.find(")" + m.group(1) + '"', m.end()) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(c + blank(text[i + 1:j - 1] if end >= 0 else text[i + 1:]))
            out.append(c if end >= 0 else "")
        elif c == '"' or (c == "'" and not digit_separator(text, i)):
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" and j + 1 < n and text[j + 1] != "\n" else 1
            closed = j < n and text[j] == c
            out.append(c + blank(text[i + 1:j]) + (c if closed else ""))
            j += 1 if closed else 0
        else:
            out.append(c)
            j = i + 1
        i = j
    return "".join(out)


def blank(s):
    return re.sub(r"[^\n]", " ", s)


def raw_string_prefix(text, i):
    j = i
    while j > 0 and re.match(r"\w", text[j - 1]):
        j -= 1
    return text[j:i] in ("R", "u8R", "uR", "UR", "LR")


def digit_separator(text, i):
    """True if the quote at i separates digits of a number (1'000'000, 0xFF'FF)."""
    j = i
    while j > 0 and re.match(r"[\w.']", text[j - 1]):
        j -= 1
    return j < i and text[j].isdigit() and i + 1 < len(text) and text[i + 1].isalnum()


def without_preprocessor(code):
    """Preprocessor lines (and their continuations) blanked: a macro's braces are not code."""
    lines, out, cont = code.split("\n"), [], False
    for line in lines:
        directive = cont or line.lstrip().startswith("#")
        out.append(" " * len(line) if directive else line)
        cont = directive and line.rstrip().endswith("\\")
    return "\n".join(out)


# --- rules 1 to 4: includes ------------------------------------------------------------------


def resolve(root, rel, kind, inc):
    """The tree-relative paths a project include may name (empty for a third-party header):
    the file the compiler finds if there is one (a quoted include is looked up in the
    including file's folder first, then from the root), else every reading of it."""
    explicit = re.match(r"\.\.?/", inc) is not None  # "./x", "../x": the including folder
    here = os.path.normpath(os.path.join(os.path.dirname(rel), inc))
    readings = [here] if kind == '"' and (explicit or os.path.isfile(os.path.join(root, here))) else []
    readings.append(os.path.normpath(inc))
    inside = []
    for c in readings if explicit else readings[::-1]:
        if not c.startswith("..") and not os.path.isabs(c) and top_dir(c) in PROJECT_DIRS:
            inside += [c] if c not in inside else []
    existing = [c for c in inside if os.path.isfile(os.path.join(root, c))]
    return existing[:1] or inside


def top_dir(path):
    return path.split(os.sep)[0]


def check_includes(root, out):
    for d, path in sources(root):
        rel = os.path.relpath(path, root)
        text = open(path, encoding="utf-8", errors="replace").read()
        code = lex(text).split("\n")
        for n, line in enumerate(text.split("\n"), 1):
            m = INCLUDE.match(line)
            if not m or not code[n - 1].lstrip().startswith("#"):  # commented out
                continue
            kind, inc = m.groups()
            targets = resolve(root, rel, kind, inc)
            problems = [p for t in targets for p in project_include_problems(d, rel, inc, t)]
            out.extend(f"{rel}:{n}: {p}" for p in problems[:1])
            if not targets:
                out.extend(f"{rel}:{n}: {p}" for p in system_include_problems(d, rel, inc))


def project_include_problems(d, rel, inc, target):
    top, shown = top_dir(target), target.replace(os.sep, "/")
    if d in ALLOWED and top not in ALLOWED[d]:
        via = "" if shown == inc else f" (as {inc})"
        yield f"include direction: {d}/ may not include {shown}{via}"
    if is_private(target) and d != "tests" and top != d:
        yield f"private header: {shown} is internal to {top}/"
    elif is_private(target) and is_header(rel) and not is_private(rel) and d != "tests":
        yield f"private header: public header {rel} includes {shown}"


def system_include_problems(d, rel, inc):
    if d in FORBIDDEN_SYSTEM and re.search(FORBIDDEN_SYSTEM[d], inc):
        yield f"dependencies: {d}/ may not include {inc}"
    if d == "core" and not CORE_SYSTEM.search(inc) and inc not in C_HEADERS:
        yield f"dependencies: core/ may include only the standard library and Eigen, not {inc}"
    if is_header(rel) and not is_private(rel):
        if d in FORBIDDEN_PUBLIC and re.search(FORBIDDEN_PUBLIC[d], inc):
            yield f"public header: {inc} must stay private (pimpl, or a *_internal.h header)"
        if inc.startswith("yaml-cpp/") and rel != os.path.join("io", "yaml_util.h"):
            yield "public header: yaml-cpp only in io/yaml_util.h"


# --- rule 5: function length -------------------------------------------------------------------

QUALIFIER = r"(const|volatile|&&|&|noexcept|override|final|mutable|constexpr|throw\s*\(\s*\)|requires\b[^{};]*)"
# The end of a function head: the parameter list's ')' (or that of noexcept(...) or of a
# trailing decltype(...)), qualifiers, then a trailing return type or an initialiser list.
SIGNATURE_END = re.compile(r"\)\s*(" + QUALIFIER + r"\s*)*(->[^{};]*|:.*)?$", re.S)
INITIALISER_LIST = re.compile(r"\)\s*(" + QUALIFIER + r"\s*)*:(?!:)(?P<rest>.*)$", re.S)
ACCESS = re.compile(r"^\s*((public|private|protected)\s*:(?!:)\s*)+")
TEMPLATE_CLASS = re.compile(r"^(template\s*<.*>\s*)?(namespace|struct|class|enum|union)\b", re.S)
NOT_FUNCTION = re.compile(r"^\s*(if|for|while|switch|do|else|try|catch|return)\b")
NAME = re.compile(r"((?:[\w~]+::)*operator\s*(?:\(\)|[^\s(]+)|[\w:~]+)\s*\(")


def classify(head, enclosing):
    """'fn' if the '{' after `head` opens a function body (or a lambda's, outside functions);
    'init' if it is part of the head (a brace initialiser in a constructor's initialiser
    list, a default argument, a braced list inside such); else 'block' (a namespace, a class
    body, a variable's initialiser)."""
    head = ACCESS.sub("", head).strip()
    if head.count("(") > head.count(")"):  # inside a parameter list or a call
        return "fn" if SIGNATURE_END.search(head) else "init"  # a lambda, or `= {}`
    if enclosing == "init":
        return "init"
    if not head or TEMPLATE_CLASS.match(head) or NOT_FUNCTION.match(head):
        return "block"
    init = INITIALISER_LIST.search(head)
    if init and init.group("rest").strip() and re.search(r"[\w>]$", head):
        return "init"  # Foo() : a_{1}, b_{2} {  -- the '{' after a_ or b_
    return "fn" if SIGNATURE_END.search(head) else "block"


def function_name(head):
    head = ACCESS.sub("", head).strip()
    lambda_var = re.search(r"([\w:]+)\s*=\s*\[[^\]]*\]\s*\(", head)
    if lambda_var:
        return lambda_var.group(1) + " (lambda)"
    names = NAME.findall(head)
    if names:
        return re.sub(r"\s+", "", names[0])
    return "lambda" if re.search(r"\]\s*\(", head) else "?"


def function_lengths(code):
    """(first line, last line, name) of each function body outside other function bodies."""
    stack, head, line, found = [], [], 1, []  # head: text since the last ';', '{' or '}'
    for ch in code:
        in_function = any(k == "fn" for k, _, _ in stack)
        enclosing = stack[-1][0] if stack else "block"
        if ch == "{" and not in_function:
            text = "".join(head)
            kind = classify(text, enclosing)
            stack.append((kind, line, function_name(text) if kind == "fn" else ""))
            head = head + ["{"] if kind == "init" else []
        elif ch == "{":
            stack.append(("block", line, ""))
        elif ch == "}":
            kind, start, name = stack.pop() if stack else ("block", line, "")
            if kind == "fn":
                found.append((start, line, name))
            if kind == "init":
                head.append("}")
            elif not any(k == "fn" for k, _, _ in stack):
                head = []
        elif ch == ";" and not in_function and enclosing != "init":
            head = []
        elif not in_function:
            head.append(ch)
        if ch == "\n":
            line += 1
    return found


def check_functions(root, limit, out):
    for d, path in sources(root):
        if d == "tests":
            continue
        rel = os.path.relpath(path, root)
        code = without_preprocessor(lex(open(path, encoding="utf-8", errors="replace").read()))
        for start, end, name in function_lengths(code):
            if end - start + 1 > limit:
                out.append(f"{rel}:{start}: function length: {name} has "
                           f"{end - start + 1} lines (at most {limit})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."))
    ap.add_argument("--max-function-lines", type=int, default=60)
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
