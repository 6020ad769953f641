"""What the driver says: its progress lines, its one-line failures and its durations."""


class Failure(Exception):
    """A step that failed; main prints it as one line."""


def log(message: str) -> None:
    """One line of progress on stdout, flushed at once (a stage may run for hours)."""
    print(f"[reproduce-paper] {message}", flush=True)


def hours(seconds: float) -> str:
    """A duration in hours from one hour up, else in minutes."""
    return f"{seconds / 3600:.2f} h" if seconds >= 3600 else f"{seconds / 60:.1f} min"
