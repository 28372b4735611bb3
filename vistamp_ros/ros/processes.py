"""A child process (this venv's python) with its output in a log file: used by vistamp-demo and the ROS tests."""

from __future__ import annotations

import subprocess
from pathlib import Path


class LoggedProcess:
    """`cmd` started with stdin closed and stdout + stderr written to `log_path`; `header`: the log's first line is
    "$ <cmd>"."""

    def __init__(self, cmd: list[str], env: dict, log_path: Path, header: bool = False):
        self.log_path = Path(log_path)
        self._log = open(self.log_path, "w")
        if header:
            self._log.write("$ " + " ".join(cmd) + "\n")
            self._log.flush()
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None
