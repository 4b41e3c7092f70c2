#!/usr/bin/env python3
"""Replace the case reference in docs/cases.md (between its reference:begin
and reference:end markers) with the output of `build/sphsoil reference`,
which is generated from the schema table in lib/schema.c.
tests/test_case.c checks that the two agree."""
import subprocess

PAGE = "docs/cases.md"
ref = subprocess.run(["build/sphsoil", "reference"], capture_output=True, text=True,
                     check=True).stdout
text = open(PAGE).read()
begin = text.index("<!-- reference:begin")
begin = text.index("\n", begin) + 1
end = text.index("<!-- reference:end -->")
open(PAGE, "w").write(text[:begin] + ref + text[end:])
