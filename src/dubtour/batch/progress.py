"""Progress: a bar on a terminal, plain lines elsewhere."""

from __future__ import annotations

import time


class Progress:
    """tqdm on a terminal; otherwise a plain line at most every ``interval`` seconds."""

    def __init__(self, total: int | None, initial: int, stream, bar: bool | None,
                 interval: float = 5.0, errors: int = 0):
        # initial, errors: the rows and errors an earlier run had done (so the counts shown
        # are the summary's)
        self.total, self.initial, self.n, self.errors = total, initial, initial, errors
        self.stream, self.interval = stream, interval
        self.t0 = self.last = time.monotonic()
        self.bar = None
        if bar is None:
            bar = hasattr(stream, "isatty") and stream.isatty()
        if bar:
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self.bar = tqdm(total=total, initial=initial, unit=" rows", file=stream,
                                dynamic_ncols=True, smoothing=0.1, desc="dubtour batch")
                if errors:
                    self.bar.set_postfix(errors=errors, refresh=False)

    def update(self, rows: int, errors: int) -> None:
        self.n += rows
        self.errors += errors
        if self.bar is not None:
            self.bar.update(rows)
            if self.errors:
                self.bar.set_postfix(errors=self.errors, refresh=False)
            return
        now = time.monotonic()
        if now - self.last >= self.interval:
            self.last = now
            self.line()

    def note(self, text: str) -> None:
        """A one-off message beside the progress (tqdm's write keeps the bar intact)."""
        if self.bar is not None:
            self.bar.write(f"dubtour batch: {text}", file=self.stream)
        else:
            print(f"dubtour batch: {text}", file=self.stream, flush=True)

    def line(self) -> None:
        elapsed = max(time.monotonic() - self.t0, 1e-9)
        rate = (self.n - self.initial) / elapsed
        text = f"dubtour batch: {self.n:,}"
        if self.total:
            text += f"/{self.total:,} rows ({100 * self.n / self.total:.1f}%)"
        else:
            text += " rows"
        text += f", {rate:,.0f} rows/s"
        if self.total and rate > 0:
            left = max(self.total - self.n, 0) / rate
            text += f", ETA {time.strftime('%H:%M:%S', time.gmtime(left))}"
        if self.errors:
            text += f", {self.errors:,} errors"
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        else:
            self.line()

