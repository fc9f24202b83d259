#!/usr/bin/env python3
"""The firmware's control period counted independently, instruction by instruction, and
set beside the firmware's own profile of it.

    scripts/period_count.py --board f405 [--firmware two-link] [tsmc-hil flags...]
                            [--check PCT] [--json]

Runs one lock-step processor-in-the-loop run (`tsmc-hil --controller qemu`, f32, 3 s,
a Telemetry every period unless the flags say otherwise) with QEMU's TCG plugin
`scripts/qemu-plugin/period_count.c` (built here with the C compiler), which counts
every instruction the firmware executes and splits them by address:
- interrupt handlers, from a handler's first instruction to its return (the handlers
  are the vector table's entries; their return instructions are found in the
  disassembly, and a conditional return or a tail call out of a handler is refused,
  since the plugin could not see it);
- main-loop passes: from one start of `Station::pass` to the next, without the handler
  instructions in between; a pass that runs `Node::control` is a control period's, a
  pass that hands bytes to the node (`Node::next_frame_handled`) and steps nothing (a
  piece of a frame) belongs to the next period, the passes that hand nothing over
  (polling, a watchdog tick) to none.
A control period is its passes' main-loop instructions plus the handler instructions
since the previous control period's pass (the measurement's bytes received, the clock's
wraps). The first period (the interrupts of the handshake's frames in it) is left out.

Printed: the plugin's mean a period (main loop, handlers, total), the firmware's own
profile's mean (`firmware_profile.period.total.mean`, the periods its Telemetry
reported), and their difference. With `--check PCT` the script fails unless the two
means agree within PCT per cent. Needs QEMU (scripts/install-qemu.sh) and the release
`tsmc-hil` (cargo build --release -p tsmc-hil); the LLVM tools of the Rust toolchain
(`rustup component add llvm-tools`) read the ELF.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "tsmc-hil"
PLUGIN_SRC = ROOT / "scripts" / "qemu-plugin" / "period_count.c"
WORK = ROOT / "target" / "period-count"


def fail(msg: str) -> None:
    sys.exit(f"period_count: {msg}")


def sh(*cmd, env=None) -> str:
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        fail(f"{' '.join(str(c) for c in cmd)} exited {p.returncode}:\n{p.stdout[-3000:]}{p.stderr[-3000:]}")
    return p.stdout


@functools.cache  # asked once a handler: the two rustc calls once a run
def llvm_tool(name: str) -> pathlib.Path:
    """llvm-nm / llvm-objdump of the Rust toolchain (the llvm-tools component)."""
    sysroot = sh("rustc", "--print", "sysroot").strip()
    host = re.search(r"^host: (\S+)$", sh("rustc", "-vV"), re.M)
    if host is None:
        fail("rustc -vV names no host")
    tool = pathlib.Path(sysroot) / "lib" / "rustlib" / host.group(1) / "bin" / name
    if not tool.exists():
        fail(f"{tool} is missing: rustup component add llvm-tools")
    return tool


def build_plugin() -> pathlib.Path:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        fail("no C compiler (cc or gcc) to build the QEMU plugin")
    WORK.mkdir(parents=True, exist_ok=True)
    so = WORK / "period_count.so"
    sh(cc, "-O2", "-Wall", "-Wextra", "-shared", "-fPIC", "-fvisibility=hidden", "-o", so, PLUGIN_SRC)
    return so


def symbols(elf: pathlib.Path) -> dict[str, tuple[int, int]]:
    """Function symbols: demangled name -> (address without the Thumb bit, size)."""
    out = sh(llvm_tool("llvm-nm"), "-C", "-S", "--defined-only", elf)
    syms = {}
    for line in out.splitlines():
        parts = line.split(None, 3)
        if len(parts) == 4 and parts[2] in "tT":
            syms[parts[3]] = (int(parts[0], 16) & ~1, int(parts[1], 16))
    return syms


def one(syms: dict[str, tuple[int, int]], pattern: str) -> int:
    found = {a for name, (a, _) in syms.items() if re.search(pattern, name)}
    if len(found) != 1:
        fail(f"expected one function matching {pattern!r} in the firmware, found {len(found)}")
    return found.pop()


def handlers(elf: pathlib.Path, syms: dict[str, tuple[int, int]]) -> dict[int, str]:
    """The vector table's handlers (but the reset entry): address -> symbol."""
    dump = sh(llvm_tool("llvm-objdump"), "-s", "-j", ".vector_table", elf)
    words = []
    for line in dump.splitlines():
        m = re.match(r"^\s*[0-9a-f]{4,8}\s+((?:[0-9a-f]{8}\s){1,4})", line)
        if m:
            words += [int.from_bytes(bytes.fromhex(w), "little") for w in m.group(1).split()]
    if len(words) < 16:
        fail(f"{elf}: no vector table read ({len(words)} words)")
    by_addr = {}  # the longest symbol at each address (aliases of size 0 aside)
    for name, (a, size) in sorted(syms.items(), key=lambda kv: kv[1][1]):
        by_addr[a] = name
    out = {}
    for w in words[2:]:  # [0] the initial stack pointer, [1] the reset handler
        a = w & ~1
        if w == 0 or a not in by_addr:
            continue
        out[a] = by_addr[a]
    return out


RET = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s+(.*)$")
CONDS = {"eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le"}


class Uncountable(Exception):
    """A handler whose returns the plugin cannot mark."""


def returns(elf: pathlib.Path, addr: int, size: int, name: str) -> list[int]:
    """The return instructions of the handler at `addr`: each unconditional, and no
    branch out of the function (a tail call would return from the exception elsewhere);
    otherwise Uncountable."""
    if size == 0:
        raise Uncountable(f"{name}: no size in the symbol table (an assembly stub)")
    dis = sh(llvm_tool("llvm-objdump"), "-d", "--no-show-raw-insn",
             f"--start-address={addr:#x}", f"--stop-address={addr + size:#x}", elf)
    rets, it_left = [], 0
    for line in dis.splitlines():
        m = RET.match(line)
        if not m:
            continue
        a, op, args = int(m.group(1), 16), m.group(2).lower(), m.group(3)
        in_it = it_left > 0
        if it_left:
            it_left -= 1
        if op.startswith("it"):
            it_left = len(op) - 1
            continue
        base = op.split(".")[0]
        is_ret = (base in ("pop", "ldm", "ldmia") and "pc" in args) or base == "bx" \
            or (base.startswith("ldr") and re.match(r"\s*pc\b", args) is not None)
        if is_ret:
            if in_it:
                raise Uncountable(f"{name}: a conditional return at {a:#x}")
            rets.append(a)
            continue
        if base == "b" or (base.startswith("b") and base[1:] in CONDS):
            t = re.search(r"0x([0-9a-f]+)", args)
            if t and not addr <= int(t.group(1), 16) < addr + size:
                raise Uncountable(f"{name}: a branch out of the handler at {a:#x} (a tail call)")
    return rets



def count(board: str, firmware: str, flags: list[str], out: pathlib.Path) -> dict:
    """One counted run: the plugin's per-period counts and the firmware's own profile."""
    if not BIN.exists():
        fail(f"{BIN} is missing: cargo build --release -p tsmc-hil")
    so = build_plugin()
    out.mkdir(parents=True, exist_ok=True)
    base = [BIN, "--controller", "qemu", "--precision", "f32", "--board", board, "--quiet", "--no-plots"]
    # a first, short run builds the firmware this scenario needs (the ELF the symbols
    # come from: tsmc-fw/target/elf/<board>-<build>; a wrong --firmware fails below,
    # its marks never met)
    sh(*base, "--duration", "0.01", "--out", out / "build", *flags)
    elf = ROOT / "tsmc-fw" / "target" / "elf" / f"{board}-{firmware}"
    if not elf.exists():
        fail(f"{elf} is missing: is `{firmware}` the build this scenario runs (two-link, planar3, spatial7, ...)?")
    syms = symbols(elf)
    pass_at = one(syms, r"^tsmc_fw::control::Station::pass(::h[0-9a-f]+)?$")
    step_at = one(syms, r"^tsmc_proto::node::Node\S*::control(::h[0-9a-f]+)?$")
    work_at = one(syms, r"^tsmc_proto::node::Node\S*::next_frame_handled(::h[0-9a-f]+)?$")
    marks = [f"pass={pass_at:x}", f"step={step_at:x}", f"work={work_at:x}"]
    hs = handlers(elf, syms)
    uncountable = []
    for a, name in sorted(hs.items()):
        size = syms[name][1]
        try:
            rs = returns(elf, a, size, name)
        except Uncountable as e:
            # (PendSV: the time-triggered pass, which a lock-step run never pends) if
            # it runs, the plugin says the count is void and this script fails
            uncountable.append(str(e))
            marks.append(f"bad={a:x}")
            continue
        marks.append(f"enter={a:x}")
        marks += [f"leave={r:x}" for r in rs]
    counts = out / "counts.txt"
    env = dict(os.environ)
    env["TSMC_QEMU_ARGS"] = " ".join(["-plugin", ",".join([str(so), *marks, f"out={counts}"])])
    sh(*base, "--duration", "3", "--out", out / "run", *flags, env=env)
    summary = json.loads((out / "run" / "summary.json").read_text())
    if summary["status"] != "ok":
        fail(f"the counted run ended {summary['status']}: {summary.get('status_reason')}")
    text = counts.read_text()
    if "# void" in text:
        fail(f"a handler the plugin cannot count ran ({'; '.join(uncountable)})")
    rows = [tuple(map(int, l.split())) for l in text.splitlines() if l and not l.startswith("#")]
    steps = summary["steps"]
    # the last period's pass is still running when the host, its last Command received,
    # stops QEMU: the plugin closes a pass at the next one's start, so it has one fewer
    if len(rows) not in (steps, steps - 1):
        fail(f"the plugin saw {len(rows)} control periods, the run stepped {steps}")
    # the first period is left out: its handler count holds the handshake's frames
    periods = rows[1:steps]
    main = [m for m, _ in periods]
    isr = [i for _, i in periods]
    total = [m + i for m, i in periods]
    p = summary["link_stats"]["firmware_profile"]
    return {
        "board": board,
        "elf": str(elf),
        "handlers": sorted(hs.values()),
        "uncountable": uncountable,
        "periods": len(periods),
        "main": {"mean": statistics.fmean(main), "median": statistics.median(main), "max": max(main)},
        "handlers_part": {"mean": statistics.fmean(isr), "median": statistics.median(isr), "max": max(isr)},
        "total": {"mean": statistics.fmean(total), "median": statistics.median(total), "max": max(total)},
        "profile": {"mean": p["period"]["total"]["mean"], "median": p["period"]["total"]["median"],
                    "max": p["period"]["total"]["max"], "periods": p["period"]["periods"]},
        "firmware_profile": p,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--board", required=True, choices=["mps2", "f405"])
    ap.add_argument("--firmware", default="two-link", help="the build the scenario runs (default two-link)")
    ap.add_argument("--check", type=float, metavar="PCT", help="fail unless the means agree within PCT %%")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--out", type=pathlib.Path, default=WORK / "run")
    args, flags = ap.parse_known_args()
    r = count(args.board, args.firmware, flags, args.out)
    diff = 100.0 * (r["profile"]["mean"] - r["total"]["mean"]) / r["total"]["mean"]
    r["difference_pct"] = diff
    if args.json:
        print(json.dumps({k: v for k, v in r.items() if k != "firmware_profile"}, indent=1))
    else:
        print(f"{args.board} {' '.join(flags)}: {r['periods']} periods counted by the plugin")
        print(f"  plugin:  {r['total']['mean']:.1f} a period (main loop {r['main']['mean']:.1f}, "
              f"handlers {r['handlers_part']['mean']:.1f}; median {r['total']['median']}, max {r['total']['max']})")
        print(f"  profile: {r['profile']['mean']:.1f} a period over {r['profile']['periods']} "
              f"(median {r['profile']['median']:.1f}, max {r['profile']['max']:.1f})")
        print(f"  profile - plugin: {diff:+.2f} %")
    if args.check is not None and abs(diff) > args.check:
        fail(f"the firmware's profile ({r['profile']['mean']:.1f}) and the plugin's count "
             f"({r['total']['mean']:.1f}) differ by {diff:+.2f} %, more than {args.check} %")


if __name__ == "__main__":
    main()
