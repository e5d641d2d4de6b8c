"""Replaces a generated block of a Markdown file with standard input, so that the figures in the
docs are written by the script that measures them and cannot go stale.

A block is delimited by two HTML comments, which Markdown does not show:

    <!-- begin NAME: written by scripts/SCRIPT, do not edit -->
    ...
    <!-- end NAME -->

    python3 scripts/doc_block.py FILE NAME <CONTENT

Exits 2, changing nothing, when FILE has no such block (or has it twice): a renamed block
must not be written silently nowhere.
"""

import os
import re
import sys


def main() -> int:
    if len(sys.argv) != 3:
        print("usage: doc_block.py FILE NAME <CONTENT", file=sys.stderr)
        return 2
    path, name = sys.argv[1:]
    text = open(path, encoding="utf-8").read()
    pattern = re.compile(
        r"(<!-- begin " + re.escape(name) + r":[^>]*-->\n)(.*?)(<!-- end " + re.escape(name) + r" -->)",
        re.S,
    )
    found = pattern.findall(text)
    if len(found) != 1:
        print(f"doc_block.py: {path} has {len(found)} blocks named {name!r}, expected 1", file=sys.stderr)
        return 2
    body = sys.stdin.read()
    if body and not body.endswith("\n"):
        body += "\n"
    text = pattern.sub(lambda m: m.group(1) + body + m.group(3), text)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)
    print(f"doc_block.py: wrote block {name!r} of {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
