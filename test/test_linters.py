# Copyright 2026 gridnav_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The ament_python linters users expect (ament_flake8, ament_pep257, ament_copyright), as `colcon test` runs them.

ament_flake8 uses ROS 2's settings with this project's line length (.flake8); ament_pep257
the ament convention, also ignoring D205, D213, D400, D401 and D415: summaries here may
wrap onto a second line and need not be imperative; and D406, D407 and D413, the numpy
section layout, so that a docstring's sections are Google's ``Args:``/``Returns:`` (as
pydocstyle's google convention has them).  ament_copyright has no PyPI wheel:
where it is missing (the venv), the same rule -- an Apache-2.0 header naming the copyright
holder in every Python file, and the LICENSE file -- is checked directly.
"""

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PATHS = [str(REPO / p) for p in ("gridnav_ros", "launch", "test", "bench", "setup.py")]
PEP257_IGNORES = ["D205", "D213", "D400", "D401", "D406", "D407", "D413", "D415"]


def _have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


@pytest.mark.flake8
@pytest.mark.linter
@pytest.mark.skipif(not _have("ament_flake8") or not _have("flake8"), reason="ament_flake8 is not installed")
def test_flake8():
    from ament_flake8.main import main_with_errors

    rc, errors = main_with_errors(argv=["--config", str(REPO / ".flake8")] + PATHS)
    assert rc == 0, f"{len(errors)} flake8 errors:\n" + "\n".join(errors[:30])


@pytest.mark.pep257
@pytest.mark.linter
@pytest.mark.skipif(not _have("ament_pep257") or not _have("pydocstyle"), reason="ament_pep257 is not installed")
def test_pep257():
    from ament_pep257.main import main

    assert main(argv=["--add-ignore", *PEP257_IGNORES, *PATHS]) == 0, "docstring style errors (see above)"


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    if _have("ament_copyright"):
        from ament_copyright.main import main

        assert main(argv=[str(REPO)]) == 0, "copyright or license errors (see above)"
        return
    license_text = (REPO / "LICENSE").read_text()
    assert "Apache License" in license_text and "Version 2.0" in license_text
    missing = []
    for path in sorted(REPO.glob("**/*.py")):
        rel = path.relative_to(REPO)
        if rel.parts[0] in (".venv", ".venv-jazzy", "build", "install", "log") or rel.parts[0].startswith("."):
            continue
        head = path.read_text().split("\n", 14)[:14]
        text = "\n".join(head)
        if "# Copyright " not in text or 'Licensed under the Apache License, Version 2.0' not in text:
            missing.append(str(rel))
    assert not missing, f"files without the Apache-2.0 copyright header: {missing}"
