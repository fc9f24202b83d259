#!/usr/bin/env python3
"""The firmware's size tables of the book, rendered from docs/numbers/firmware.json
(which scripts/firmware.sh writes after building every firmware) into the marked blocks
of docs/src/firmware.md: the sizes exist once, in the JSON, with the rustc that made
them. `--check` fails when the page does not say what the JSON holds."""

import json
import pathlib
import sys

from pages import render

ROOT = pathlib.Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "src" / "firmware.md"


def table(builds):
    out = [
        "| build | features | profile | text | rodata | flash (budget) | RAM (data + bss) | panic paths |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for b in builds:
        out.append(
            f"| {b['build']} | `{b['features']}` | {b['profile']} | {b['text']:,} | {b['rodata']:,} "
            f"| {b['flash']:,} ({b['budget'] // 1024} KiB) | {b['ram']:,} | {b['panic_paths'].strip() or 'none'} |"
        )
    return "\n".join(out)


def main():
    numbers = json.loads((ROOT / "docs" / "numbers" / "firmware.json").read_text())
    builds = numbers["builds"]
    planar = [b for b in builds if "spatial" not in b["build"]]
    spatial = [b for b in builds if "spatial" in b["build"]]
    blocks = {
        "<!-- numbers: firmware-sizes -->": f"Built with {numbers['rustc']}.\n\n" + table(planar),
        "<!-- numbers: spatial-sizes -->": table(spatial),
    }
    text = PAGE.read_text()
    new = text
    for start, body in blocks.items():
        new = render(new, start, "<!-- /numbers -->", body, PAGE.relative_to(ROOT))
    if "--check" in sys.argv[1:]:
        if new != text:
            sys.exit("firmware-tables: docs/src/firmware.md differs from docs/numbers/firmware.json: run scripts/firmware.sh")
        return
    PAGE.write_text(new)
    print(f"firmware-tables: {len(builds)} builds into {PAGE.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
