#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Function length check (issue 16): no function in src/ longer than 60 lines, none in the host
code longer than 80. A function is a top-level definition whose body opens with '{' in column 0
(the tree's style); its length is the number of lines from the signature's first line to the
closing '}' in column 0. Usage: check_func_length.py LIMIT FILE... ; exit 1 and a list when any
function is longer."""
import re, sys

def functions(path):
    lines = open(path, encoding="utf-8", errors="replace").read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("{"):
            # walk back to the signature's first line: stop at a blank line, a line ending in
            # ';' or '}' or a preprocessor/comment line
            j = i - 1
            while j > 0 and lines[j - 1].strip() and not re.search(r"[;}]\s*$|^\s*(#|/\*|\*|//)", lines[j - 1]):
                j -= 1
            sig = " ".join(l.strip() for l in lines[j:i])
            k = i + 1
            while k < len(lines) and not lines[k].startswith("}"):
                k += 1
            m = re.search(r"(\w+)\s*\(", sig)
            if m and "=" not in sig.split("(")[0]:
                yield m.group(1), j + 1, k - j + 1
            i = k + 1
        else:
            i += 1

limit = int(sys.argv[1])
bad = []
for p in sys.argv[2:]:
    for name, line, n in functions(p):
        if n > limit:
            bad.append((n, p, line, name))
for n, p, line, name in sorted(bad, reverse=True):
    print(f"{p}:{line}: {name}() is {n} lines (limit {limit})")
sys.exit(1 if bad else 0)
