#!/usr/bin/env python3
"""Style check: no function over 120 lines, no file over 600 lines.

Scope: the C++ sources (.cpp, .hpp, .h, .cc) of rt/, numerics/, app/, cli/ and daemon/, tests,
schemas and vendored code excepted (see is_checked). A function's length is
counted from the line of its signature's first token to the line of its
closing brace, both included; lambdas and local classes count towards the
function they sit in.

How it finds functions without a compiler. Comments, string and character
literals and preprocessor lines are blanked first (keeping line breaks), then
every brace is classified by the text since the previous ';', '{' or '}':
'namespace' or 'extern "C"' opens a namespace scope, 'class'/'struct'/'union'
(after any 'template <...>') a class scope, 'enum' or an '=' initialiser an
opaque block, and anything else with a parameter list '(...)' a function
body. Inside namespace and class scopes it keeps looking (inline member
functions count); a function or an opaque block is skipped to its matching
brace. That is a heuristic, good for this code base's style (it is checked
against the function lengths the issue lists), not a C++ parser.

Report-only by default: it prints the offenders and exits 0. With
AMB_STYLE_STRICT=1 in the environment it exits 1 when there is any.

Usage: function_and_file_length.py SOURCE_DIR [--max-function N] [--max-file N]
"""
import os
import re
import sys

MAX_FUNCTION = 120
MAX_FILE = 600
ROOTS = ("rt", "numerics", "app", "cli", "daemon")
EXTENSIONS = (".cpp", ".hpp", ".h", ".cc")
EXCLUDED_PARTS = ("/tests/", "/test/", "/vendor/", "/third_party/", "/schema/", "/generated/")


def is_checked(rel_path):
    p = "/" + rel_path.replace(os.sep, "/")
    if not p.endswith(EXTENSIONS):
        return False
    if any(part in p for part in EXCLUDED_PARTS):
        return False
    name = os.path.basename(p)
    return not (name.endswith("_test.cpp") or name.startswith("schema"))


def blank_non_code(text):
    """Comments, literals and preprocessor lines become spaces; newlines stay."""
    out = []
    i, n = 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == "#":
            # a preprocessor line, with its backslash continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c == "\n":
            out.append(c)
            at_line_start = True
            i += 1
            continue
        if not c.isspace():
            at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("".join(ch if ch == "\n" else " " for ch in text[i:j]))
            i = j
            continue
        raw = re.match(r'R"([^(\s]*)\(', text[i:i + 20])
        if raw:
            end = text.find(")" + raw.group(1) + '"', i)
            j = n if end < 0 else end + len(raw.group(1)) + 2
            out.append('""' + "".join(ch if ch == "\n" else " " for ch in text[i + 2:j]))
            i = j
            continue
        if c in "\"'":
            # a digit separator (1'000) is not a character literal
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * max(0, min(j, n) - i - 1) + (c if j < n else ""))
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def strip_template_prefix(header):
    h = header.strip()
    while h.startswith("template"):
        k = h.find("<")
        if k < 0:
            break
        depth = 0
        for j in range(k, len(h)):
            if h[j] == "<":
                depth += 1
            elif h[j] == ">":
                depth -= 1
                if depth == 0:
                    h = h[j + 1:].strip()
                    break
        else:
            break
    h = re.sub(r"^\[\[.*?\]\]\s*", "", h)
    return h


def classify(header):
    h = strip_template_prefix(header)
    if re.match(r"^(inline\s+)?namespace\b", h) or re.match(r'^extern\s+""', h):
        return "namespace"
    if re.match(r"^(enum)\b", h):
        return "opaque"
    if re.match(r"^(class|struct|union)\b", h) and "(" not in re.sub(r"alignas\s*\([^)]*\)", "", h):
        return "class"
    if re.search(r"=\s*$", h) or re.search(r"[^=!<>]=[^=]", h.split("(")[0] if "(" in h else h):
        return "opaque"
    if "(" in h and ")" in h:
        return "function"
    return "opaque"


def functions(code):
    """(name, first_line, last_line) of every function body in blanked code."""
    found = []
    stack = []  # kinds of the open scopes that we descend into
    header_start = 0
    i, n = 0, len(code)
    line_of = [0] * (n + 1)
    line = 1
    for k, ch in enumerate(code):
        line_of[k] = line
        if ch == "\n":
            line += 1
    line_of[n] = line
    while i < n:
        c = code[i]
        if c in ";":
            header_start = i + 1
        elif c == "}":
            if stack:
                stack.pop()
            header_start = i + 1
        elif c == "{":
            header = code[header_start:i]
            kind = classify(header)
            if kind in ("namespace", "class"):
                stack.append(kind)
                header_start = i + 1
            else:
                depth, j = 0, i
                while j < n:
                    if code[j] == "{":
                        depth += 1
                    elif code[j] == "}":
                        depth -= 1
                        if depth == 0:
                            break
                    j += 1
                if kind == "function":
                    first = header_start + (len(header) - len(header.lstrip()))
                    name_match = re.search(r"([~\w:<>]+|operator\s*\S+)\s*\((?:[^()]|\([^()]*\))*\)[^()]*$",
                                           " ".join(header.split()))
                    name = name_match.group(1) if name_match else " ".join(header.split())[:60]
                    found.append((name, line_of[first], line_of[min(j, n)]))
                i = j
                header_start = j + 1
        i += 1
    return found


def main(argv):
    args = list(argv[1:])
    max_function, max_file = MAX_FUNCTION, MAX_FILE
    if "--max-function" in args:
        k = args.index("--max-function")
        max_function = int(args[k + 1])
        del args[k:k + 2]
    if "--max-file" in args:
        k = args.index("--max-file")
        max_file = int(args[k + 1])
        del args[k:k + 2]
    if len(args) != 1:
        print(__doc__)
        return 2
    src = args[0]
    offenders = []
    n_files = n_functions = 0
    for root in ROOTS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(src, root)):
            dirnames.sort()
            for fn in sorted(filenames):
                rel = os.path.relpath(os.path.join(dirpath, fn), src)
                if not is_checked(rel):
                    continue
                with open(os.path.join(src, rel), encoding="utf-8", errors="replace") as f:
                    text = f.read()
                n_files += 1
                n_lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
                if n_lines > max_file:
                    offenders.append(f"{rel}: file has {n_lines} lines (> {max_file})")
                for name, first, last in functions(blank_non_code(text)):
                    n_functions += 1
                    length = last - first + 1
                    if length > max_function:
                        offenders.append(f"{rel}:{first}: {name} has {length} lines (> {max_function})")
    strict = os.environ.get("AMB_STYLE_STRICT", "") == "1"
    print(f"style: {n_files} files, {n_functions} functions checked; limits {max_function} lines per function, "
          f"{max_file} per file; {len(offenders)} offender(s)" + ("" if strict else " (report only; AMB_STYLE_STRICT=1 fails on them)"))
    for o in offenders:
        print("  " + o)
    return 1 if (strict and offenders) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
