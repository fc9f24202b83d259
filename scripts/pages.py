"""The marked blocks of the docs that scripts write numbers into: the text between
`<!-- numbers: NAME -->` (or an mdBook `<!-- ANCHOR: NAME -->`) and its closing marker
is the script's, rendered from a JSON in docs/numbers; the rest of the page is prose.
Shared by scripts/results.py and scripts/firmware-tables.py."""

import sys


def render(text, start, end, body, file):
    """`text` with the block between `start` and the next `end` replaced by `body`;
    exits naming `file` and the marker when a marker is missing."""
    a = text.find(start)
    if a < 0:
        sys.exit(f"{file} has no {start}")
    a += len(start)
    b = text.find(end, a)
    if b < 0:
        sys.exit(f"{file} has no {end} after {start}")
    return text[:a] + "\n" + body + "\n" + text[b:]
