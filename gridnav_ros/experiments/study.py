"""The study protocol: what a study function receives and returns.

A study is a function ``study(ctx) -> dict`` that trains what it needs,
writes its tables and plots through ``ctx.report`` and returns its headline
figures (they go to ``results.json`` and the index of ``run all``).  It
reads its sizes through :meth:`StudyContext.pick`, so the same code runs at
full size and in the tiny ``smoke`` size the tests use.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .report import Report


@dataclass
class StudyContext:
    """Where a study writes, how big it runs and with which seeds."""

    name: str
    out_dir: Path
    smoke: bool
    seeds: tuple[int, ...]
    report: Report

    def pick(self, full, smoke):
        """``smoke`` in the smoke size, else ``full``."""
        return smoke if self.smoke else full

    def claim(self, rows: list[tuple[str, str, str, str]]) -> None:
        """The seed-versus-here table: (measure, seed's figure, here, optimum)."""
        self.report.heading("Headline: the seed's figures beside ours")
        self.report.table(["measure", "seed", "here (mean ± std over seeds)", "optimum"], rows)


@dataclass(frozen=True)
class Study:
    """One named, seeded study of a seed document."""

    name: str
    seed_doc: str                 # "000", "001", ... or "S&B"
    title: str
    func: Callable[[StudyContext], dict[str, Any]]
    seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    smoke_seeds: tuple[int, ...] = (1, 2)
    needs: tuple[str, ...] = ()   # optional modules it cannot run without ("torch", "gymnasium")
