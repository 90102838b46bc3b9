"""A progress bar on stderr: done of total, the rate and the time left.

On a terminal it redraws one line; elsewhere (a log, CI) it prints a line
at each tenth of the work, so a log shows progress without a line per item.
"""

import sys
import time


def _duration(s):
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    return f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"


class Progress:
    """``update(n)`` after each n items; ``close()`` ends the line.

    ``already`` items were done before it started (a resumed run): they
    count towards the total, not towards the rate.
    """

    def __init__(self, total, what, stream=None, width=24, already=0):
        self.total, self.what, self.width, self.already = total, what, width, already
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self.done, self.started, self.shown = already, time.monotonic(), -1
        self.update(0)

    def line(self):
        elapsed = time.monotonic() - self.started
        rate = (self.done - self.already) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        filled = int(self.width * self.done / self.total) if self.total else self.width
        bar = "#" * filled + "." * (self.width - filled)
        eta = _duration(left) if rate > 0 else "?"
        return f"[{bar}] {self.done}/{self.total} {self.what}, {rate:.3g}/s, {eta} left"

    def update(self, n=1):
        self.done += n
        if self.tty:
            self.stream.write("\r" + self.line())
            self.stream.flush()
            return
        tenth = 10 * self.done // self.total if self.total else 10
        if tenth != self.shown:
            self.shown = tenth
            print(self.line(), file=self.stream, flush=True)

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
