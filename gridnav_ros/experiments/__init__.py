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

"""The seeds' studies, reproducible: ``gridnav experiment list | run NAME | run all``.

Python API::

    from gridnav_ros.experiments import list_studies, run_study, run_all
    for study in list_studies():
        print(study.name, study.title)
    result = run_study("s000_cliff", "runs/experiments", smoke=False, seeds=None)
    result.report          # runs/experiments/s000_cliff/report.md
    result.headline        # the study's headline figures (also in results.json)
    figures = compute_study("s000_cliff", smoke=True).headline   # a dataclass; nothing written

Each study is ``compute`` (trains, returns a dataclass of its figures) plus
``render`` (writes the report from that result alone); see :mod:`.study`.

Each study writes ``report.md`` (tables, the seed's figures beside ours and
the optimum), its PNG plots and ``results.json`` into ``out_dir/NAME/``.
``smoke=True`` runs a tiny size (seconds; what the tests use); ``seeds``
replaces the study's own seeds.  ``run_all`` also writes ``out_dir/index.md``.
"""

from __future__ import annotations

import importlib

#: The API and the module each name comes from: imported at first use, so that ``gridnav``'s
#: parser (``experiments.cli``) does not load every study for a ``gridnav train``.
_API = {"Study": ".study", "StudyContext": ".study", "StudyResult": ".runner", "compute_study": ".runner",
        "get_study": ".runner", "list_studies": ".runner", "run_all": ".runner", "run_study": ".runner"}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
