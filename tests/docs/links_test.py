#!/usr/bin/env python3
"""Checks the documentation's links and paths (ctest label "doc").

Over README.md, docs/*.md and every README.md under examples/ and tests/:

- every relative Markdown link `[text](target)` names a file or folder of
  the repository, and its `#anchor`, if any, a heading of that page;
- every path in backticks that starts at a top folder of the repository
  (`core/...`, `docs/...`, `tests/...`, ...) exists (`{a,b}` alternatives
  are expanded; paths in build/ or with placeholders are not checked);
- no page mentions a path outside the repository that a user does not have
  (`../shared`, `/work/`): the real data sets are named by a placeholder
  (docs/data.md).

Usage: links_test.py [REPOSITORY_ROOT]; prints every problem as
file:line: message and exits 1 if there is one.
"""

import itertools
import pathlib
import re
import sys
import unicodedata

TOP_FOLDERS = ("apps", "benchmarks", "core", "docs", "examples", "plugins",
               "tests")
FORBIDDEN = ((re.compile(r"\.\./shared\b"), "../shared"),
             (re.compile(r"/work/"), "/work/"))
LINK = re.compile(r"(?<!!)\[(?:[^\]\\]|\\.)*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)"
                  r"|!\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"(`+)(.+?)\1")
PLACEHOLDER = re.compile(r"[A-Z]{3,}|<|>|\.\.\.|…|\*|\$|%")


def pages(root):
    found = [root / "README.md"]
    found += sorted((root / "docs").glob("*.md"))
    for folder in ("examples", "tests"):
        found += sorted((root / folder).glob("**/README.md"))
    return [p for p in found if p.is_file()]


def slug(heading):
    """GitHub's anchor for a heading."""
    text = re.sub(r"`", "", heading.strip()).lower()
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    kept = []
    for c in text:
        if c in " -_" or unicodedata.category(c)[0] in "LN":
            kept.append(c)
    return "".join(kept).replace(" ", "-")


def anchors(page, cache={}):
    if page not in cache:
        seen = {}
        result = set()
        in_code = False
        for line in page.read_text(encoding="utf-8").splitlines():
            if line.lstrip().startswith("```"):
                in_code = not in_code
                continue
            m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
            if m and not in_code:
                base = slug(m.group(1))
                n = seen.get(base, 0)
                seen[base] = n + 1
                result.add(base if n == 0 else f"{base}-{n}")
            for a in re.findall(r"<a\s+(?:name|id)=\"([^\"]+)\"", line):
                result.add(a)
        cache[page] = result
    return cache[page]


def expand(path):
    """`core/src/x.{h,cc}` -> [core/src/x.h, core/src/x.cc]."""
    parts = re.split(r"\{([^{}]*)\}", path)
    choices = [[p] if i % 2 == 0 else p.split(",")
               for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def check_page(root, page):
    problems = []
    rel = page.relative_to(root)
    in_code = False
    for number, line in enumerate(
            page.read_text(encoding="utf-8").splitlines(), 1):
        where = f"{rel}:{number}"
        for pattern, name in FORBIDDEN:
            if pattern.search(line):
                problems.append(f"{where}: a path users do not have "
                                f"({name}): {line.strip()}")
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        prose = CODE_SPAN.sub("", line)
        for m in LINK.finditer(prose):
            target = m.group(1) or m.group(2)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):
                continue  # https:, mailto:
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                problems.append(f"{where}: broken link {target}")
                continue
            if root.resolve() not in dest.resolve().parents and \
                    dest.resolve() != root.resolve():
                problems.append(f"{where}: link leaves the repository: "
                                f"{target}")
                continue
            if anchor and dest.suffix == ".md" and \
                    anchor not in anchors(dest):
                problems.append(f"{where}: no heading for #{anchor} in "
                                f"{dest.relative_to(root.resolve())}")
        for m in CODE_SPAN.finditer(line):
            for word in m.group(2).split():
                word = word.strip("(),;:'\"")
                word = re.sub(r":\d+(:\d+)?$", "", word)  # file:line
                first = word.split("/")[0]
                if first not in TOP_FOLDERS or "/" not in word:
                    continue
                if PLACEHOLDER.search(word):
                    continue
                for path in expand(word):
                    if not (root / path).exists():
                        problems.append(f"{where}: no such file or folder "
                                        f"{path}")
    return problems


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else
                        pathlib.Path(__file__).resolve().parents[2])
    checked = pages(root)
    problems = []
    for page in checked:
        problems += check_page(root, page)
    for p in problems:
        print(p)
    print(f"links_test: {len(checked)} pages, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
