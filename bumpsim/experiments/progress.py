"""Progress bars for long loops over runs or files (tqdm on stderr; one line per update when
stderr is not a terminal, e.g. a Snakemake log)."""
from __future__ import annotations

import sys


class _LineWriter:
    """A file for tqdm that ends every redraw with a newline, so a log file gets one progress
    line per update instead of one long line of carriage returns."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, s):
        s = s.replace("\r", "")
        if s.strip():
            self.stream.write(s.rstrip("\n") + "\n")

    def flush(self):
        self.stream.flush()


def progress(iterable, total=None, desc=None):
    """tqdm progress bar on stderr: redrawn in place on a terminal, one line per update (at most
    every 2 s) in a log file."""
    from tqdm import tqdm

    tty = sys.stderr.isatty()
    out = sys.stderr if tty else _LineWriter(sys.stderr)
    return tqdm(iterable, total=total, desc=desc, file=out,
                mininterval=0.2 if tty else 2.0, ascii=not tty, dynamic_ncols=tty,
                ncols=None if tty else 90)
