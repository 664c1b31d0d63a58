"""The Python examples of docs/python.md and the README run as written (a test checkpoint stands
in for runs/rt1)."""

import os
import re

import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
DOC = os.path.join(ROOT, "docs", "python.md")


def blocks(path=DOC):
    text = open(path).read()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_doc_has_its_three_examples():
    assert len(blocks()) == 3


@pytest.mark.parametrize("k", range(3))
def test_example_runs(k, trained, capsys):
    code = blocks()[k].replace('"runs/rt1"', repr(trained("rel-fnn")))
    exec(compile(code, f"docs/python.md example {k + 1}", "exec"), {})
    out = capsys.readouterr().out
    assert out.strip(), "every example prints its result"


def test_readme_example_runs(capsys):
    (code,) = blocks(os.path.join(ROOT, "README.md"))
    exec(compile(code, "README.md example", "exec"), {})
    assert "intrusions" in capsys.readouterr().out
