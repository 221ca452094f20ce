"""Starting ``dubtour serve`` as a real process on a free loopback port, for the serve tests."""

from __future__ import annotations

import os
import queue
import re
import signal
import subprocess
import sys
import threading


class Server:
    """``dubtour serve --port 0 ARGS`` in a subprocess; ``url`` is the address it printed."""

    def __init__(self, *args: str, timeout: float = 60.0) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "dubtour.cli", "serve", "--port", "0", *args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=os.environ.copy())
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        first = self.next_line(timeout)
        match = re.search(r"http://\S+", first or "")
        if match is None:
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError(f"dubtour serve did not print its address: {self.output}")
        self.url = match.group(0)

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.output.append(line)
            self.lines.put(line)
        self.lines.put(None)

    def next_line(self, timeout: float) -> str | None:
        try:
            return self.lines.get(timeout=timeout)
        except queue.Empty:
            return None

    def interrupt(self, timeout: float = 20.0) -> int:
        """Ctrl-C, as a terminal sends it; the exit status."""
        self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.interrupt()
