"""The study's progress bar (rich): people done of N, people per minute, elapsed, time to go."""

from __future__ import annotations

from collections.abc import Callable

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text


class PeoplePerMinute(ProgressColumn):
    """The finishing rate, in people per minute."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("--/min" if speed is None else f"{60.0 * speed:.0f}/min")


class StudyProgress:
    """``update(done, total, failed)`` drives either a rich bar (``enabled=True``), a callback,
    or nothing; use as a context manager."""

    def __init__(self, progress: bool | Callable[[int, int, int], None], label: str, total: int):
        self._callback = progress if callable(progress) else None
        self._bar: Progress | None = None
        self._label = label
        self._total = total
        if progress is True:
            self._bar = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                PeoplePerMinute(),
                TextColumn("{task.fields[failed]} failed"),
                TimeElapsedColumn(),
                TextColumn("to go"),
                TimeRemainingColumn(),
            )

    def __enter__(self) -> StudyProgress:
        if self._bar is not None:
            self._bar.start()
            self._task = self._bar.add_task(self._label, total=self._total, failed=0)
        return self

    def start_at(self, done: int, failed: int) -> None:
        """Count the people finished before a resume, without counting them in the rate."""
        if self._bar is not None:
            self._bar.reset(self._task, total=self._total, completed=done)
            self._bar.update(self._task, failed=failed)
        if self._callback is not None:
            self._callback(done, self._total, failed)

    def update(self, done: int, failed: int) -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=done, failed=failed)
        if self._callback is not None:
            self._callback(done, self._total, failed)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.stop()
