"""Reading a 5x5 grid of material codes out of a chat model's free text.

Models wrap designs in ``<begin>`` / ``<end>`` as asked, or not; write numpy arrays, nested
lists, bare digit rows, code fences, or prose around them. The parser looks inside the last
``<begin>...<end>`` block if there is one (else the whole text), then takes the last run of
five rows of five codes; failing that, a block whose digits number exactly 25. Anything else
is ``None``: an answer that cannot be read is counted by the search, never an exception.
"""

from __future__ import annotations

import re

import numpy as np

_BLOCK = re.compile(r"<begin>(.*?)(?:<end>|$)", re.IGNORECASE | re.DOTALL)
_ROW = re.compile(r"\[\s*(\d)\s*[,\s]\s*(\d)\s*[,\s]\s*(\d)\s*[,\s]\s*(\d)\s*[,\s]\s*(\d)\s*\]")
_BARE_ROW = re.compile(r"^[\s\[\(]*(\d)[\s,]+(\d)[\s,]+(\d)[\s,]+(\d)[\s,]+(\d)[\s,\]\)]*$")


def parse_grid(text: str, shape: tuple[int, int] = (5, 5), materials: int = 5):
    """The design in ``text`` as an int64 array of ``shape``, or ``None``."""
    if not isinstance(text, str):
        return None
    blocks = _BLOCK.findall(text)
    region = blocks[-1] if blocks else text
    rows, width = shape
    found = [tuple(map(int, m)) for m in _ROW.findall(region)]
    if len(found) < rows:
        found = [tuple(map(int, m.groups())) for line in region.splitlines()
                 if (m := _BARE_ROW.match(line))]  # fmt: skip
    if len(found) >= rows:
        grid = np.array(found[-rows:], dtype=np.int64)
    else:
        digits = re.findall(r"\d+", region)
        if len(digits) != rows * width:
            return None
        grid = np.array([int(d) for d in digits], dtype=np.int64).reshape(shape)
    if grid.shape != shape or grid.min() < 0 or grid.max() >= materials:
        return None
    return grid
