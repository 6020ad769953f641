"""The commands the driver runs: one-line failures, and stopping them when a stage ends
early."""

import signal
import subprocess
import threading

from .console import Failure


class Children:
    """The commands `run` has going, so that a stage ending early (a Ctrl-C to the driver
    alone, or another run's failure) stops them at once instead of after their chunk."""

    def __init__(self):
        self.procs: set[subprocess.Popen] = set()
        self.lock = threading.Lock()

    def add(self, proc: subprocess.Popen, stopping: threading.Event | None) -> None:
        """Tracks `proc`; terminates it at once when the stage has begun to stop."""
        with self.lock:
            self.procs.add(proc)
        # A stop that came between the caller's check and this add found no proc to stop.
        if stopping is not None and stopping.is_set():
            proc.terminate()

    def discard(self, proc: subprocess.Popen) -> None:
        """Stops tracking `proc`, which has ended."""
        with self.lock:
            self.procs.discard(proc)

    def terminate(self) -> int:
        """Sends SIGTERM to every running command; how many there were."""
        with self.lock:
            procs = list(self.procs)
        for proc in procs:
            try:
                proc.terminate()
            except ProcessLookupError:
                pass  # it ended on its own meanwhile
        return len(procs)


CHILDREN = Children()


def run(cmd: list, stopping: threading.Event | None = None, **kw) -> subprocess.CompletedProcess:
    """Runs a command; a failure is one line naming it and its last error line. With
    `stopping`, a stage that has begun to stop terminates it (see `Children`)."""
    cmd = [str(c) for c in cmd]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          **kw) as proc:
        CHILDREN.add(proc, stopping)
        try:
            stdout, stderr = proc.communicate()
        except BaseException:
            proc.kill()  # as subprocess.run does, so a Ctrl-C leaves no orphan
            raise
        finally:
            CHILDREN.discard(proc)
    done = subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)
    if done.returncode in (-signal.SIGINT, -signal.SIGTERM):
        # A Ctrl-C at a terminal (or a job manager's SIGTERM to the group) reaches the
        # command and the driver together; whichever the driver sees first, it is an
        # interruption (exit 130), not a failure.
        raise KeyboardInterrupt
    if done.returncode != 0:
        lines = (done.stderr or done.stdout).strip().splitlines() or ["(no output)"]
        raise Failure(f"`{' '.join(cmd[:3])} ...` failed ({done.returncode}): {lines[-1]}")
    return done


def run_streamed(cmd: list, **kw) -> None:
    """Runs a long command with its output shown; a failure is one line."""
    cmd = [str(c) for c in cmd]
    code = subprocess.run(cmd, **kw).returncode
    if code != 0:
        raise Failure(f"`{' '.join(cmd[:3])} ...` failed ({code}); its output is above")
