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

"""What the sweep tests compare: each trial folder's summary figures and episode records, less the timings."""

from __future__ import annotations

import json
from pathlib import Path

from gridnav_ros.core.records.metrics import RESULT_FIELDS


def sweep_trials(folder: Path) -> dict[str, tuple[dict, list[dict]]]:
    """Each trial's summary figures and episode records, less the timings."""
    out = {}
    for t in sorted((folder / "trials").iterdir()):
        summary = json.loads((t / "summary.json").read_text())
        recs = [json.loads(line) for line in (t / "episodes.jsonl").read_text().splitlines()]
        for r in recs:
            r.pop("wall_time_s")
        out[t.name] = ({k: summary[k] for k in RESULT_FIELDS}, recs)
    return out
