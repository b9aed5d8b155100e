"""The `bipedpbc` command's entry point. It lives outside the package so that the interrupt rule
holds from its first line: Ctrl-C at any moment, while numpy and the compiled core import too,
ends the command with one line on stderr and exit code 130, never a traceback."""
import io
import os
import signal
import sys


class _OwnLinesOnly(io.TextIOBase):
    """stderr after a Ctrl-C: the command's own lines ("bipedpbc ...") reach the terminal; what
    the libraries print while they unwind (a Dask cluster cut short, asyncio's tasks, ignored
    exceptions in callbacks) does not."""

    def __init__(self, fd: int):
        self.fd, self.pending = fd, ""

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.pending += text
        *lines, self.pending = self.pending.split("\n")
        for line in lines:
            if line.startswith("bipedpbc"):
                os.write(self.fd, (line + "\n").encode())
        return len(text)


def _interrupted(signum, frame):
    if not _interrupted.seen:
        _interrupted.seen = True
        # What unwinds from here (closing the cluster, removing temporaries) is not interrupted
        # again, and what it prints is not the user's business: C-level writes to fd 2 go to
        # /dev/null, Python's through the filter to the terminal.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        sys.stderr.flush()
        terminal = os.dup(2)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
        sys.stderr = _OwnLinesOnly(terminal)
        files = sys.modules.get("bipedpbc.files")
        if files is not None:  # a run stops before its manifest even if the interrupt is swallowed
            files.INTERRUPTED.set()
    raise KeyboardInterrupt


_interrupted.seen = False
signal.signal(signal.SIGINT, _interrupted)  # at import: before the library's imports start


def main() -> None:
    try:
        from bipedpbc.cli import main as run

        code = run()
    except KeyboardInterrupt:
        code = None
    except BaseException:  # an extension's initialization turns a Ctrl-C into an ImportError
        if not _interrupted.seen:
            raise
        code = None
    # A Ctrl-C that a library swallowed (Dask's start-up can) still ends the command as interrupted.
    if code is None or (_interrupted.seen and code != 130):
        code = 130
        print(f"bipedpbc{' ' + sys.argv[1] if len(sys.argv) > 1 else ''}: interrupted", file=sys.stderr)
    sys.exit(code)


if __name__ == "__main__":
    main()
