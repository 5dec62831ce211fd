#!/usr/bin/env python3
"""Loads on a benchmarked path that cannot be store-forwarded.

A load that takes bytes from more than one store still in flight, or more
bytes than the one store wrote, cannot get its data from the store buffer:
it waits until those stores reach the cache, and so does all that depends on
it. On the ~100-cycle step line such a stall cost 3–4 ns (see
docs/performance.md). This script finds such loads from an exact trace of every
memory access (valgrind's lackey) of one benchmark case:

    scripts/store_forwarding.py                      # case step_line_all
    scripts/store_forwarding.py --key step_line_all_reordered --iters 2000

It prints each load instruction of the FMU that, on most iterations, reads
bytes written by a different-shaped store within the last WINDOW
instructions, with the stores it overlaps. "In flight" is approximated by
that window (about one step line); the real drain time depends on the
core, so treat the list as candidates to measure, not as verdicts.
Needs valgrind, objdump and a release build (it runs `cargo bench --no-run`).
"""

import argparse
import bisect
import collections
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def bench_binary():
    out = subprocess.run(
        ["cargo", "bench", "-p", "quartercar", "--bench", "c_abi", "--no-run", "--message-format=json"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["target"]["name"] == "c_abi":
            return msg["executable"]
    sys.exit("store_forwarding: no c_abi bench binary found")


def text_section(so):
    """(vma, size) of the library's .text section."""
    out = subprocess.run(["objdump", "-h", so], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) > 4 and f[1] == ".text":
            return int(f[3], 16), int(f[2], 16)
    sys.exit(f"store_forwarding: no .text in {so}")


def disassembly(so):
    """address -> (function, instruction text), from objdump."""
    out = subprocess.run(["objdump", "-d", "-C", "--no-show-raw-insn", so], capture_output=True, text=True,
                         check=True).stdout
    code, fn = {}, "?"
    for line in out.splitlines():
        m = re.match(r"^([0-9a-f]+) <(.*)>:$", line)
        if m:
            fn = m.group(2)
            continue
        m = re.match(r"^\s*([0-9a-f]+):\s+(.*)$", line)
        if m:
            code[int(m.group(1), 16)] = (fn, m.group(2).strip())
    return code


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--key", default="step_line_all", help="benchmark case (benches/c_abi.rs --only KEY)")
    ap.add_argument("--iters", type=int, default=2000, help="iterations traced")
    ap.add_argument("--so", default=os.path.join(ROOT, "target/release/libquartercar.so"))
    ap.add_argument("--window", type=int, default=600, help="instructions a store counts as in flight")
    args = ap.parse_args()
    so = os.path.realpath(args.so)
    bench = bench_binary()
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "lackey.log")
        ld = os.path.join(tmp, "ld")
        # The dynamic loader reports where it maps the library (the harness
        # never unloads it, so valgrind's own unload message does not come).
        env = dict(os.environ, LD_DEBUG="files", LD_DEBUG_OUTPUT=ld)
        subprocess.run(["valgrind", "-v", "--tool=lackey", "--trace-mem=yes", f"--log-file={log}", bench, "--so",
                        so, "--only", args.key, "--runs", "1", "--iters", str(args.iters)],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        vma, size = text_section(so)
        base = load_base(tmp, so)
        hazards = scan(log, base + vma, base + vma + size, args.window)
    code = disassembly(so)
    report(hazards, code, vma, args)


def load_base(tmp, so):
    """The library's load address, from the LD_DEBUG=files output in `tmp`."""
    for name in os.listdir(tmp):
        if not name.startswith("ld."):
            continue
        lines = open(os.path.join(tmp, name), errors="replace").read().splitlines()
        for i, line in enumerate(lines):
            m = re.search(r"file=(\S+) \[0\];\s+generating link map", line)
            if m and os.path.realpath(m.group(1)) == so:
                for follow in lines[i + 1:i + 4]:
                    b = re.search(r"base: (0x[0-9a-f]+)", follow)
                    if b:
                        return int(b.group(1), 16)
    sys.exit("store_forwarding: the dynamic loader did not report where it mapped the library")


def scan(log, start, end, window):
    """Per load pc (runtime, in [start, end)): how often it was a hazard, and the store pcs involved."""
    last = {}  # byte address -> (store id, address, size, pc, instruction index)
    count = collections.Counter()
    partners = collections.defaultdict(collections.Counter)
    pc, n_instr, store_id = 0, 0, 0
    for line in open(log, errors="replace"):
        if line.startswith("I  "):
            pc = int(line[3:line.index(",")], 16)
            n_instr += 1
            continue
        if not line.startswith(" "):
            continue
        kind = line[1]
        if kind not in "LSM":
            continue
        addr_s, size_s = line[3:].strip().split(",")
        addr, size = int(addr_s, 16), int(size_s)
        if kind in "LM" and start <= pc < end:
            covering = {last[b] for b in range(addr, addr + size) if b in last}
            recent = {s for s in covering if n_instr - s[4] <= window}
            if recent:
                whole = len(covering) == 1 and (lambda s: s[1] <= addr and addr + size <= s[1] + s[2])(
                    next(iter(covering)))
                if not whole:
                    count[pc] += 1
                    for s in recent:
                        partners[pc][(s[3], s[2])] += 1
        if kind in "SM":
            store_id += 1
            rec = (store_id, addr, size, pc, n_instr)
            for b in range(addr, addr + size):
                last[b] = rec
    return start, end, count, partners


def report(hazards, code, vma, args):
    start, end, count, partners = hazards
    to_file = lambda pc: pc - start + vma
    found = [(pc, c) for pc, c in count.items() if c >= args.iters // 2]
    print(f"{args.key}: {len(found)} load(s) not forwardable on most of {args.iters} iterations "
          f"(stores in flight = within {args.window} instructions)")
    for pc, c in sorted(found, key=lambda x: -x[1]):
        fn, ins = code.get(to_file(pc), ("?", "?"))
        print(f"  {c:6d}x  {ins}   ({fn}, at {to_file(pc):#x})")
        for (spc, size), k in partners[pc].most_common(4):
            label = code.get(to_file(spc), ("outside the FMU", ""))
            where = f"{label[1]}   ({label[0]})" if start <= spc < end else "(a store outside the FMU)"
            print(f"            after the {size}-byte store ({k}x) {where}")
    return found


if __name__ == "__main__":
    main()
