#!/usr/bin/env python3
"""Cycle estimate for the firmware's control period on a 168 MHz Cortex-M4F, from the
instructions QEMU executed.

Run the processor-in-the-loop with QEMU's translation and execution log:

    TSMC_QEMU_ARGS="-d in_asm,exec,nochain -D /tmp/qemu.log" \\
      cargo run --release -p tsmc-hil -- --controller qemu --board f405 \\
      --precision f32 --duration 0.3 --quiet --no-plots --out /tmp/pil
    scripts/cycles.py /tmp/qemu.log --periods 298 --instructions 8700

`in_asm` gives each translation block's instructions, `exec,nochain` every execution of
a block; together, every executed instruction. The work of the control periods is
separated from the polling of an idle main loop by execution count: a block of the
main loop run more than --idle-factor times a period on average is taken for a polling
block and left out (which also leaves out the per-byte loops of the main loop; the
result is used as a ratio, cycles per instruction, not as a count).

Each instruction is weighted by its class with the Cortex-M4 cycle counts (ARM DDI
0439B table 3-1 and the FPU's table 7-1): ALU, MOV, compares, MUL, 32x32->64 multiplies,
VADD/VSUB/VMUL/VCVT/VMOV 1; LDR, LDRD-halves, VLDR, VSTR 2; STR 1 (buffered); LDM/STM/
PUSH/POP and VLDM/VSTM/VPUSH/VPOP 1 + registers; VMLA/VMLS/VFMA/VFMS 3; VDIV/VSQRT 14;
SDIV/UDIV 7 (2-12); a branch 1 + 2 for the pipeline refill when taken (conditional
branches counted taken half the time). Flash wait states (5 at 168 MHz): the ART
accelerator's prefetch hides them for straight-line code; each taken branch into a line
not in its 1 KB instruction cache costs up to 5 more cycles, so the upper estimate adds
5 cycles a taken branch and the lower none. The result is a cycles-per-instruction
ratio for the period's work, applied to the firmware's own instruction count of a
period (--instructions, the run summary's mean total).
"""
import argparse
import collections
import re
import sys

BLOCK = re.compile(r"0x([0-9a-f]{8}):\s+[0-9a-f]{4}(?: [0-9a-f]{4})?\s+(\S+)\s*(.*)")
TRACE = re.compile(r"Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]{8})/")


def regs(operands):
    """Registers in a {...} list (ranges counted)."""
    m = re.search(r"\{([^}]*)\}", operands)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(re.sub(r"\D", "", b)) - int(re.sub(r"\D", "", a)) + 1
        elif part:
            n += 1
    return n


def cycles(mnemonic, operands):
    """(cycles without wait states, taken-branch weight) of one instruction."""
    m = mnemonic.lower().split(".")[0]
    base = re.sub(r"(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)$", "", m) if m not in ("bls", "bhs") else m
    if m.startswith("it"):
        return 1, 0
    if m in ("vdiv", "vsqrt"):
        return 14, 0
    if m in ("vmla", "vmls", "vfma", "vfms", "vnmla", "vnmls", "vfnma", "vfnms"):
        return 3, 0
    if m in ("vldm", "vstm", "vpush", "vpop", "vldmia", "vstmia", "vstmdb", "vldmdb"):
        return 1 + regs(operands), 0
    if m in ("vldr", "vstr"):
        return 2, 0
    if m.startswith("v"):
        return 1, 0
    if m in ("ldm", "stm", "push", "pop", "ldmia", "stmia", "stmdb", "ldmdb"):
        n = 1 + regs(operands)
        if m == "pop" and "pc" in operands:
            return n + 2, 1
        return n, 0
    if m in ("ldrd", "strd"):
        return 3, 0
    if m.startswith("ldr") or m.startswith("ldrex"):
        return 2, 0
    if m.startswith("str"):
        return 1, 0
    if m in ("sdiv", "udiv"):
        return 7, 0
    if m in ("b", "bl", "blx", "bx"):
        return 3, 1
    if base in ("b",) or m in ("cbz", "cbnz") or (m.startswith("b") and len(m) == 3 and m not in ("bic", "bfc", "bfi")):
        return 2, 0.5  # conditional: taken half the time
    return 1, 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--periods", type=int, required=True, help="control periods in the log (the run summary's)")
    ap.add_argument("--instructions", type=float, required=True, help="the firmware's mean instructions a period (run summary)")
    ap.add_argument("--idle-factor", type=float, default=3.0)
    ap.add_argument("--mhz", type=float, default=168.0)
    a = ap.parse_args()
    tbs, syms, counts = {}, {}, collections.Counter()
    block, sym = None, "?"
    with open(a.log) as f:
        for line in f:
            if line.startswith("IN: "):
                sym, block = line[4:].strip(), None
            elif (m := BLOCK.match(line)):
                if block is None:  # a block's first instruction: its address is its key
                    block = []
                    tbs[int(m.group(1), 16)] = block
                    syms[int(m.group(1), 16)] = sym
                block.append((m.group(2), m.group(3)))
            elif (m := TRACE.match(line)):
                counts[int(m.group(1), 16)] += 1
    if not counts:
        sys.exit("no executed blocks in the log: was QEMU run with -d in_asm,exec,nochain?")
    ins = cyc = taken = 0.0
    idle_ins = 0
    per_fn = collections.Counter()
    for addr, n in counts.items():
        block = tbs.get(addr)
        if not block:
            continue
        in_loop = syms[addr].startswith("_ZN7tsmc_fw3run")
        if in_loop and n > a.idle_factor * a.periods:
            idle_ins += n * len(block)
            continue
        for mn, ops in block:
            c, t = cycles(mn, ops)
            ins += n
            cyc += n * c
            taken += n * t
        per_fn[syms[addr]] += n * len(block)
    cpi_lo = cyc / ins
    cpi_hi = (cyc + 5 * taken) / ins
    print(f"work: {ins / a.periods:,.0f} instructions a period in the log's blocks (idle polling left out: {idle_ins / a.periods:,.0f} a period)")
    print(f"cycles per instruction of the period's work: {cpi_lo:.2f} (no wait states) to {cpi_hi:.2f} (5 wait states on every taken branch)")
    lo, hi = a.instructions * cpi_lo, a.instructions * cpi_hi
    print(f"a period of {a.instructions:,.0f} instructions: {lo:,.0f}-{hi:,.0f} cycles, {lo / a.mhz:.1f}-{hi / a.mhz:.1f} us at {a.mhz:.0f} MHz")
    print("largest functions (instructions a period):")
    for s, n in per_fn.most_common(8):
        print(f"  {n / a.periods:8,.0f}  {s}")


if __name__ == "__main__":
    main()
