"""What long work shows in the terminal: the one progress bar (songs, shards, steps), the console."""

from __future__ import annotations


class progress_bar:
    """A rich progress bar: `with progress_bar(on, label, total) as advance: ... advance()`; a no-op when off."""

    def __init__(self, enabled: bool, label: str, total: int) -> None:
        self.enabled, self.label, self.total = enabled, label, total

    def __enter__(self):
        if not self.enabled:
            return lambda: None
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._bar = Progress(
            TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn(), console=Console(stderr=True),
        )
        self._bar.__enter__()
        task = self._bar.add_task(self.label, total=self.total)
        return lambda: self._bar.advance(task)

    def __exit__(self, *exc) -> None:
        if self.enabled:
            self._bar.__exit__(*exc)


def console(stderr: bool = False):
    """A rich console; piped or captured output is not cut at 80 columns (song ids are long)."""
    from rich.console import Console

    out = Console(stderr=stderr)
    return out if out.is_terminal else Console(stderr=stderr, width=160)


def report_errors(errors: dict[str, str]) -> None:
    """Prints one red line per failed input on stderr."""
    err = console(stderr=True)
    for message in errors.values():
        err.print(f"[red]error:[/red] {message}", highlight=False, soft_wrap=True)
