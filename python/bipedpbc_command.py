"""The `bipedpbc` command's entry point. It lives outside the package so that the interrupt rule
holds from its first line: Ctrl-C at any moment, while numpy and the compiled core import too,
ends the command with one line on stderr and exit code 130, never a traceback."""
import io
import os
import signal
import sys


class _OwnLinesOnly(io.TextIOBase):
    """stderr after a Ctrl-C: the command's line that says so ("bipedpbc ...: interrupted...")
    reaches the terminal; what the libraries print while they unwind (a Dask cluster cut short,
    asyncio's tasks, ignored exceptions in callbacks) does not."""

    def __init__(self, fd: int):
        self.fd, self.pending, self.said = fd, "", False

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.pending += text
        *lines, self.pending = self.pending.split("\n")
        for line in lines:
            if line.startswith("bipedpbc") and ": interrupted" in line and not self.said:
                os.write(self.fd, (line + "\n").encode())
                self.said = True
        return len(text)


def _interrupted(signum, frame):
    if _interrupted.seen:  # a second Ctrl-C: the first one's unwinding takes too long; stop now
        print(f"bipedpbc{_command()}: interrupted", file=sys.stderr, flush=True)
        os._exit(130)
    _interrupted.seen = True
    # What unwinds from here (closing the cluster, removing temporaries) prints nothing the user
    # needs: C-level writes to fd 2 go to /dev/null, Python's through the filter, which lets one
    # line through.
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


def _command() -> str:
    return f" {sys.argv[1]}" if len(sys.argv) > 1 else ""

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
        print(f"bipedpbc{_command()}: interrupted", file=sys.stderr)
    sys.exit(code)


if __name__ == "__main__":
    main()
