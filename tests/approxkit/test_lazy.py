"""`approxkit.lazy`: a package's exports are imported on first use and are then the very
objects an eager ``from M import name`` would give — for a package written here and for
approxkit and robotics themselves (each in a fresh interpreter)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = {
    "__init__.py": '''
from typing import TYPE_CHECKING

from approxkit.lazy import lazy_exports

if TYPE_CHECKING:
    from pkg.heavy import Thing, helper as renamed
    from pkg.tool import tool
    from pkg import extra

__all__ = ["Thing", "renamed", "tool", "extra"]
lazy_exports(__name__, __file__)
''',
    "heavy.py": "import sys\nsys.heavy_imports = getattr(sys, 'heavy_imports', 0) + 1\n"
                "class Thing: pass\ndef helper(): return 'helped'\n",
    "tool.py": "def tool(): return 'tool'\n",
    "extra.py": "VALUE = 3\n",
}

CHECKS = '''
import sys
import pkg
assert "pkg.heavy" not in sys.modules and "pkg.tool" not in sys.modules
assert sorted(set(pkg.__all__) - set(dir(pkg))) == []
from pkg import Thing
assert sys.heavy_imports == 1 and pkg.Thing is sys.modules["pkg.heavy"].Thing
assert pkg.renamed() == "helped" and sys.heavy_imports == 1
import pkg.tool                       # the submodule shares its name with its export
assert pkg.tool is sys.modules["pkg.tool"].tool and pkg.tool() == "tool"
assert pkg.extra.VALUE == 3           # a submodule its package does not import
try:
    pkg.missing
except AttributeError as exc:
    assert "'pkg' has no attribute 'missing'" in str(exc)
else:
    raise AssertionError("no AttributeError")
print("ok")
'''

# Every export of a real package is what its defining module holds, also after importing the
# submodules that share an export's name; and the exports are exactly __all__.
REAL = '''
import importlib, json, sys
from approxkit.lazy import _origins
name = sys.argv[1]
package = importlib.import_module(name)
loaded_by_import = sorted(m for m in sys.modules if m.startswith(name + "."))
origins = _origins(package)
for export, (module, attribute) in origins.items():
    importlib.import_module(module)
for export, (module, attribute) in origins.items():
    defining = sys.modules[module]
    expected = getattr(defining, attribute, None) or sys.modules[module + "." + attribute]
    assert getattr(package, export) is expected, export
print(json.dumps({"all": sorted(package.__all__), "exports": sorted(origins),
                  "loaded_by_import": loaded_by_import}))
'''


def run(code: str, *args: str, path: Path | None = None) -> str:
    env_path = [str(path)] if path else []
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=300, env={"PYTHONPATH": ":".join(env_path + sys.path)})
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_exports_are_imported_on_first_use_and_are_the_eager_objects(tmp_path):
    (tmp_path / "pkg").mkdir()
    for name, text in PACKAGE.items():
        (tmp_path / "pkg" / name).write_text(text)
    assert run(CHECKS, path=tmp_path) == "ok\n"


@pytest.mark.parametrize("package, light", [("approxkit", ["approxkit.lazy"]),
                                            ("robotics", [])])
def test_a_real_package_exports_all_its_names_lazily(package, light):
    found = json.loads(run(REAL, package))
    assert found["exports"] == found["all"]
    assert found["loaded_by_import"] == light
