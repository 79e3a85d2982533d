"""The code in README.md and docs/guide.md runs, and prints what the text says it prints."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```python\n(.*?)```", re.S)


def python_blocks(name: str) -> list[str]:
    return BLOCK.findall((ROOT / name).read_text())


def expected_output(block: str) -> list[str]:
    """The ``# ...`` lines that directly follow a print call are its expected output."""
    lines, out, after_print = block.splitlines(), [], False
    for line in lines:
        if line.lstrip().startswith("print("):
            after_print = True
        elif after_print and line.startswith("# "):
            out.append(line[2:])
        else:
            after_print = False
    return out


CASES = [(name, i, block) for name in ("README.md", "docs/guide.md")
         for i, block in enumerate(python_blocks(name))]


@pytest.mark.parametrize(("name", "index", "block"), CASES, ids=[f"{n}#{i}" for n, i, _ in CASES])
def test_documented_code_runs_and_prints_what_it_says(tmp_path, name, index, block):
    script = tmp_path / "example.py"
    script.write_text(block)
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                            timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    expected = expected_output(block)
    assert expected, f"{name} block {index} shows no output to check"
    assert result.stdout.splitlines() == expected
