"""A progress bar for runs of several tasks, on a terminal only (tqdm, the `dask` extra).

The one line per result stays as it was; on a terminal tqdm prints it above the bar, so piped or
captured output (CI logs, tests) is exactly the lines and nothing else.
"""
from __future__ import annotations

import sys


class Progress:
    def __init__(self, total: int, enabled: bool):
        self._bar = None
        if enabled and total > 1 and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # no bar without the extra; the lines still count
                tqdm = None
            if tqdm is not None:
                self._bar = tqdm(total=total, file=sys.stderr, unit="task", dynamic_ncols=True, leave=False)

    def line(self, text: str, stream) -> None:
        """A result's line, above the bar when there is one, and one more task done."""
        if self._bar is None:
            print(text, file=stream, flush=True)
            return
        self._bar.write(text, file=stream)
        self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
