#!/usr/bin/env python3
"""Tests of docs/api/doxygen_filter.py, the reader of the headers' comments.

Usage: doxygen_filter_test.py [REPOSITORY_ROOT] (ctest label "doc").
"""

import pathlib
import sys
import unittest

ROOT = pathlib.Path(sys.argv.pop(1) if len(sys.argv) > 1 else
                    pathlib.Path(__file__).resolve().parents[2])
sys.path.insert(0, str(ROOT / "docs" / "api"))
import doxygen_filter  # noqa: E402


def run(text):
    return "\n".join(doxygen_filter.filter_header(
        [line + "\n" for line in text.split("\n")]))


class DoxygenFilterTest(unittest.TestCase):

    def test_opening_block_describes_the_file(self):
        out = run("// Widget: does things.\n// Second line.\n#ifndef W_H_")
        self.assertEqual(
            out, "/** Widget: does things.\nSecond line. \\file */\n#ifndef W_H_")

    def test_block_before_a_declaration_documents_it(self):
        out = run("#pragma once\nnamespace m {\n// Adds.\n// Really.\n"
                  "int Add(int a, int b);\n// One line.\nint One();\n}")
        self.assertIn("/** Adds.\nReally. */\nint Add(int a, int b);", out)
        self.assertIn("/// One line.\nint One();", out)

    def test_trailing_comment_and_aligned_continuation(self):
        out = run("#pragma once\nstruct S {\n  int a = 0;  // the a\n"
                  "              // more a\n  int b;\n};")
        self.assertIn("  int a = 0;  ///< the a\n              ///< more a\n"
                      "  int b;", out)

    def test_function_bodies_and_closing_braces_are_left_alone(self):
        text = ("#pragma once\nnamespace m {\ninline int F() {\n"
                "  // inside the body\n  return 1;  // one\n}\n"
                "}  // namespace m\n#endif  // W_H_")
        out = run(text)
        self.assertIn("  // inside the body\n  return 1;  // one\n", out)
        self.assertIn("}  // namespace m\n#endif  // W_H_", out)

    def test_indented_run_keeps_its_layout_but_list_continuations_do_not(self):
        out = run("#pragma once\n// Methods:\n//   none   nothing\n"
                  "//   joint  all\n// - an item\n//   continued\nint X();")
        self.assertIn("Methods: @verbatim\nnone   nothing\n"
                      "joint  all @endverbatim\n- an item\n  continued */", out)

    def test_string_literals_hold_no_comment(self):
        out = run('#pragma once\nconst char* kUrl = "http://x";  // the URL')
        self.assertIn('const char* kUrl = "http://x";  ///< the URL', out)

    def test_every_public_header_keeps_its_line_count(self):
        headers = sorted((ROOT / "core" / "include" / "macrocal").glob("*.h"))
        headers += sorted((ROOT / "plugins").glob("*/*.h"))
        self.assertGreater(len(headers), 40)
        for header in headers:
            lines = header.read_text(encoding="utf-8").splitlines(True)
            out = doxygen_filter.filter_header(lines)
            self.assertEqual(len(out), len(lines), str(header))


if __name__ == "__main__":
    unittest.main()
