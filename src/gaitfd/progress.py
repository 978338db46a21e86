"""Progress on the terminal: a spinner per stage and progress bars on a TTY, plain log lines
otherwise (CI, pipes)."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


class Reporter:
    """Stage messages and progress bars on stderr; ``quiet`` silences everything but errors."""

    def __init__(self, quiet: bool = False):
        self.console = Console(stderr=True, highlight=False)
        self.quiet = quiet
        self.tty = self.console.is_terminal

    def info(self, text: str) -> None:
        if not self.quiet:
            self.console.print(text) if self.tty else print(text, file=sys.stderr, flush=True)

    @contextmanager
    def stage(self, name: str):
        t0 = time.perf_counter()
        if self.quiet:
            yield
            return
        if self.tty:
            with self.console.status(f"{name} …"):
                yield
        else:
            print(f"{name} …", file=sys.stderr, flush=True)
            yield
        self.info(f"  {name}: done in {time.perf_counter() - t0:.1f} s")

    @contextmanager
    def bar(self, name: str, total: float, unit: str = ""):
        """A progress bar; yields update(advance_to, text="")."""
        if self.quiet:
            yield lambda *a, **k: None
            return
        if not self.tty:
            last = [-1]

            def update(done, text=""):
                step = int(10 * done / total) if total else 10
                if step > last[0]:
                    last[0] = step
                    print(f"  {name}: {done:.3g}/{total:.3g} {unit} {text}", file=sys.stderr, flush=True)

            yield update
            return
        cols = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[text]}"),
                TimeElapsedColumn(), TimeRemainingColumn())
        with Progress(*cols, console=self.console, transient=True) as p:
            task = p.add_task(name, total=total, text="")
            yield lambda done, text="": p.update(task, completed=done, text=text)
