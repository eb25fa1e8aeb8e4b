#!/usr/bin/env python3
"""Doxygen input filter: reads macrocal's plain `//` header comments as docs.

The public headers are documented with ordinary `//` comments (Google
style). Doxygen runs this filter on every header (INPUT_FILTER in
Doxyfile.in); it turns the comments into Doxygen comments without changing
the number of lines, so that warnings point at the right line:

- the comment block that opens a header describes the file (`\\file`);
- a block of full-line comments at namespace or class scope documents the
  declaration that follows it (a one-line comment is its brief
  description);
- a comment after a declaration on the same line documents that declaration
  (`///<`), and so do full-line comments aligned under it;
- an indented run of comment lines that is not a list item's continuation
  (a table, a formula) keeps its layout (`@verbatim`);
- comments inside function bodies, closing-brace comments
  (`}  // namespace macrocal`) and preprocessor lines are left alone.

Usage: doxygen_filter.py HEADER (writes the filtered header to stdout).
"""

import re
import sys

SCOPE_KEYWORDS = re.compile(r"\b(namespace|class|struct|union|enum)\b")
FULL_LINE_COMMENT = re.compile(r"^(\s*)//(?![/!])(.*)$")
LIST_ITEM = re.compile(r"^([-*]|\d+[.)]) ")
INDENTED = re.compile(r"^  +\S")


def code_part(line):
    """The code of a line and the column of its `//` comment (or -1).

    String and character literals are skipped, so `"//"` is no comment.
    """
    i, quote = 0, None
    while i < len(line):
        c = line[i]
        if quote:
            if c == "\\":
                i += 2
                continue
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif line.startswith("//", i):
            return line[:i], i
        elif line.startswith("/*", i):
            end = line.find("*/", i + 2)
            if end < 0:
                return line[:i], -1
            i = end + 2
            continue
        i += 1
    return line, -1


def render_block(block, is_file):
    """A block of full-line comments, [(indent, text)], as one /** */ block.

    The text keeps its own indentation (markdown lists); indented runs
    outside lists (tables, formulas) become @verbatim, dedented.
    """
    texts = [t[1:] if t.startswith(" ") else t for _, t in block]
    in_list = False
    runs, run = [], []
    for i, t in enumerate(texts):
        if INDENTED.match(t) and not in_list:
            run.append(i)
            continue
        if run:
            runs.append(run)
            run = []
        if LIST_ITEM.match(t):
            in_list = True
        elif not t.startswith(" "):
            in_list = False
    if run:
        runs.append(run)
    prefix = [""] * len(texts)
    for run in runs:
        depth = min(len(texts[i]) - len(texts[i].lstrip()) for i in run)
        for i in run:
            texts[i] = texts[i][depth:]
        if run[0] > 0:
            texts[run[0] - 1] += " @verbatim"
        else:
            prefix[run[0]] = "@verbatim "
        texts[run[-1]] += " @endverbatim"
    if len(block) == 1 and not is_file:
        return [block[0][0] + "/// " + prefix[0] + texts[0]]
    lines = []
    for i, t in enumerate(texts):
        if i == 0:
            lines.append(block[0][0] + "/** " + prefix[i] + t)
        else:
            lines.append(prefix[i] + t)
    if is_file:
        lines[-1] += " \\file"
    lines[-1] += " */"
    return lines


def filter_header(lines):
    out = []
    block = []  # the full-line doc comments being collected
    block_is_file = True  # the header's opening block
    # One entry per open brace: True if it opens a scope whose comments
    # document declarations (namespace, class, struct, union, enum).
    braces = []
    statement = ""  # code since the last ';', '{' or '}'
    trailing_column = -1  # column of the last line's `///<` comment

    def flush():
        nonlocal block_is_file
        if block:
            out.extend(render_block(block, block_is_file))
            block.clear()
        block_is_file = False

    for number, line in enumerate(lines):
        body = line.rstrip("\n")
        full = FULL_LINE_COMMENT.match(body)
        if full:
            indent, text = full.group(1), full.group(2)
            if trailing_column >= 0 and len(indent) == trailing_column:
                out.append(indent + "///<" + text)
            elif all(braces) and (number == len(block) or not block_is_file):
                block.append((indent, text))
            else:
                flush()
                out.append(body)
            continue
        flush()
        trailing_column = -1
        if body.strip().startswith("#"):
            out.append(body)
            continue
        documenting = all(braces)
        code, column = code_part(body)
        for c in code:
            if c == "{":
                braces.append(
                    SCOPE_KEYWORDS.search(statement) is not None
                    and "(" not in statement)
                statement = ""
            elif c == "}":
                if braces:
                    braces.pop()
                statement = ""
            elif c == ";":
                statement = ""
            else:
                statement += c
        code_end = code.rstrip()
        comment = body[column + 2:] if column >= 0 else ""
        if (column >= 0 and documenting and all(braces)
                and not code_end.lstrip().startswith("}")
                and code_end.endswith((";", ",", "{"))
                and not comment.startswith(("/", "!"))
                and "NOLINT" not in comment):
            if code_end.endswith("{"):
                # `enum Kind {  // text` documents the enum itself.
                out.append(body[:column] + "///" + comment)
            else:
                out.append(body[:column] + "///<" + comment)
                trailing_column = column
            continue
        out.append(body)
    flush()
    return out


def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        lines = f.readlines()
    sys.stdout.write("\n".join(filter_header(lines)) + "\n")


if __name__ == "__main__":
    main()
