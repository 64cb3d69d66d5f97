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

"""The documentation says what the code does: docs/ros.md's parameter tables are the specs'."""

from pathlib import Path

from gridnav_ros.nodes.params import markdown_tables

REPO = Path(__file__).resolve().parents[1]


def test_parameter_tables_are_generated_from_the_specs():
    text = (REPO / "docs" / "ros.md").read_text()
    marker = "<!-- parameter tables: generated -->\n"
    start = text.index(marker) + len(marker)
    end = text.index("<!-- end of parameter tables -->")
    assert text[start:end] == markdown_tables(), (
        "docs/ros.md is out of date: paste the output of python -m gridnav_ros.nodes.params")
