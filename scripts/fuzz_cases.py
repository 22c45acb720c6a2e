#!/usr/bin/env python3
"""Mutation fuzzer for pfsph's case files: bad input must get a clear error, never a crash.

Each trial takes one of the shipped cases (cases/, validation/cases/, tests/data/; the
published-size ch5 fractures excluded: millions of particles), changes it at random (a
value replaced by a value of another kind, a number scaled by 1e-12 .. 1e12 or negated, a
line deleted, duplicated or renamed, a table copied or dropped, the file cut short, stray
bytes), runs `pfsph check` on it and, when check accepts it, a few steps of `pfsph run`.
--target particles changes, the same ways, a particle file (LAMMPS data, CSV, XYZ, exported
from the tiny test case) that the case reads its walls from; --target sets keeps the case and
gives it one to three random `--set` overrides (a key of the case, or one that is not there;
a value of another kind, or the case's own scaled); --target restart continues a run of the
tiny case (stopped at step 20) after changing its directory (a --set, an edited case.toml or
overrides.txt, a file cut short, deleted or with a bit flipped, run.json's status);
--target analyze changes a file of a short run's output (a snapshot, snapshots.pvd,
series.csv, run.json, case.toml: a bit flipped, cut short, bytes inserted, a number of its
header changed) and runs one `pfsph analyze` on the run or its last snapshot.

A finding is a trial where pfsph
  - exits with a code other than 0 or 2 (check) or 0, 2, 3 (run): a crash, an abort, an
    uncaught exception;
  - runs past the time limit (a hang, or a case it should refuse as too large) without
    having warned that the case is slow (SLOW_WARNINGS);
  - refuses the case (exit 2) without naming the case file, or with a message that is the C++
    library's, not pfsph's ("vector::_M_range_check", "stod", "bad_alloc", ...).
Every process runs under a memory limit (--memory-mib), so a mutation that asks for billions
of particles must be refused, not left to the kernel.

Usage: python3 scripts/fuzz_cases.py --pfsph build/pfsph [--target cases|particles|sets|restart|analyze]
       [--trials N] [--seed S] [--steps N] [--time-limit S] [--memory-mib M] [--keep DIR]
Exit status 1 when a trial found something (each finding is printed with its mutation;
--keep DIR keeps the case files of the findings).
The same seed and binary give the same trials.
"""
import argparse
import os
import random
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXCLUDE = {"ch5-smooth-fracture.toml", "ch5-rough-fracture-d10.toml", "ch5-rough-fracture-d20.toml"}

# Values of every TOML kind, and the awkward numbers.
POOL = [
    "0", "-1", "1", "0.0", "-0.0", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "+inf",
    "2147483648", "9223372036854775807", "-9223372036854775808", "4294967296", "1e20",
    '""', '"x"', '"auto"', '"none"', '"\\u0000"', "true", "false", "[]", "[1]", "[1, 2]",
    "[0.0, 0.0, 0.0]", "[-1.0, -1.0, -1.0]", "[1e300, 1e300, 1e300]", "[nan, 0.0, 0.0]",
    "[1, 2, 3, 4]", '["a", "b", "c"]', "[[1, 2], [3, 4]]", "[[0.0, 1.0], [1.0, nan]]",
    "{ a = 1 }", "1979-05-27T07:32:00Z", "0x10", "1_000", "[0.0, 1.0, 0.0]",
]
LIBRARY_MESSAGES = ["vector::", "basic_string", "_M_", "bad_alloc", "std::", "stoi", "stod",
                    "stoul", "terminate called", "Assertion", "out_of_range", "invalid_argument",
                    "what():", "Segmentation", "core dumped"]

KEY_LINE = re.compile(r"^(\s*)([A-Za-z0-9_\-\.\"]+)(\s*=\s*)(.*?)\s*(#.*)?$")
TABLE_LINE = re.compile(r"^\s*\[")


def seeds():
    files = []
    for d in ("cases", "validation/cases", "tests/data"):
        for f in sorted((ROOT / d).glob("*.toml")):
            if f.name not in EXCLUDE:
                files.append(f)
    return files


def value_lines(lines):
    """Indices of one-line `key = value` lines (not inside a multi-line array)."""
    out, open_brackets = [], 0
    for i, line in enumerate(lines):
        code = line.split("#", 1)[0]
        if open_brackets > 0:  # a continuation line of a multi-line value
            open_brackets += code.count("[") + code.count("{") - code.count("]") - code.count("}")
            continue
        m = KEY_LINE.match(line)
        if m and not TABLE_LINE.match(line):
            v = m.group(4)
            open_brackets = v.count("[") + v.count("{") - v.count("]") - v.count("}")
            if open_brackets == 0:
                out.append(i)
    return out


def blocks(lines):
    """(start, end) of each [table] / [[array]] block."""
    starts = [i for i, l in enumerate(lines) if re.match(r"^\s*\[", l) and not KEY_LINE.match(l)]
    return [(s, starts[k + 1] if k + 1 < len(starts) else len(lines)) for k, s in enumerate(starts)]


def scale_number(v, rng):
    try:
        x = float(v)
    except ValueError:
        return None
    choice = rng.randrange(4)
    if choice == 0:
        return repr(-x) if x != 0 else "-1.0"
    if choice == 1:
        return "0.0" if "." in v or "e" in v.lower() else "0"
    k = rng.choice([-12, -9, -6, -3, -2, -1, 1, 2, 3, 6, 9, 12])
    return repr(x * 10.0 ** k)


def mutate(text, rng):
    """A changed case text and a one-line description of the change."""
    lines = text.split("\n")
    vl = value_lines(lines)
    bl = blocks(lines)
    op = rng.choice(["value", "value", "value", "number", "number", "number", "delete", "duplicate",
                     "rename", "copy-table", "drop-table", "truncate", "bytes", "swap", "two"])
    if op == "two":
        t1, d1 = mutate(text, rng)
        t2, d2 = mutate(t1, rng)
        return t2, d1 + " + " + d2
    if op in ("value", "number", "delete", "duplicate", "rename", "swap") and not vl:
        op = "truncate"
    if op in ("copy-table", "drop-table") and not bl:
        op = "truncate"
    if op == "value" or op == "number":
        i = rng.choice(vl)
        m = KEY_LINE.match(lines[i])
        new = scale_number(m.group(4), rng) if op == "number" else None
        if new is None:
            if op == "number":
                nums = [j for j in vl if scale_number(KEY_LINE.match(lines[j]).group(4), random.Random(0))]
                if nums:
                    i = rng.choice(nums)
                    m = KEY_LINE.match(lines[i])
                    new = scale_number(m.group(4), rng)
            if new is None:
                new = rng.choice(POOL)
        lines[i] = m.group(1) + m.group(2) + m.group(3) + new
        return "\n".join(lines), f"line {i + 1}: {m.group(2)} = {new}"
    if op == "delete":
        i = rng.choice(vl)
        desc = f"line {i + 1} deleted: {lines[i].strip()}"
        del lines[i]
        return "\n".join(lines), desc
    if op == "duplicate":
        i = rng.choice(vl)
        lines.insert(i + 1, lines[i])
        return "\n".join(lines), f"line {i + 1} duplicated: {lines[i].strip()}"
    if op == "rename":
        i = rng.choice(vl)
        m = KEY_LINE.match(lines[i])
        key = m.group(2)
        new_key = rng.choice([key + "s", key[:-1] or "k", key.upper(), "body." + key, key + ".x"])
        lines[i] = m.group(1) + new_key + m.group(3) + m.group(4)
        return "\n".join(lines), f"line {i + 1}: key {key} -> {new_key}"
    if op == "swap":
        i, j = rng.choice(vl), rng.choice(vl)
        mi, mj = KEY_LINE.match(lines[i]), KEY_LINE.match(lines[j])
        lines[i] = mi.group(1) + mi.group(2) + mi.group(3) + mj.group(4)
        lines[j] = mj.group(1) + mj.group(2) + mj.group(3) + mi.group(4)
        return "\n".join(lines), f"values of {mi.group(2)} (line {i + 1}) and {mj.group(2)} (line {j + 1}) swapped"
    if op == "copy-table":
        s, e = rng.choice(bl)
        lines[e:e] = lines[s:e]
        return "\n".join(lines), f"table at line {s + 1} ({lines[s].strip()}) copied"
    if op == "drop-table":
        s, e = rng.choice(bl)
        desc = f"table at line {s + 1} ({lines[s].strip()}) dropped"
        del lines[s:e]
        return "\n".join(lines), desc
    if op == "truncate":
        k = rng.randrange(len(text) + 1)
        return text[:k], f"cut at byte {k} of {len(text)}"
    # bytes
    k = rng.randrange(len(text) + 1)
    junk = rng.choice(["\x00", "\udcff", "\udcb0", "\ufffd", "[", "]", "=", '"', "\\", "[[", "\t", "\r", "é", "\x1b[2J"])
    return text[:k] + junk + text[k:], f"{junk!r} inserted at byte {k}"


def mutate_particle_file(text, rng):
    """A changed particle file (LAMMPS data, CSV or XYZ) and a description of the change."""
    lines = text.split("\n")
    op = rng.choice(["token", "token", "token", "token", "delete", "duplicate", "truncate", "bytes", "header"])
    if op in ("token", "header"):
        # a whitespace- or comma-separated token: in the first lines (the header) or anywhere
        i = rng.randrange(min(len(lines), 20)) if op == "header" else rng.randrange(len(lines))
        parts = re.split(r"([ ,\t]+)", lines[i])
        words = [k for k in range(0, len(parts), 2) if parts[k]]
        if words:
            k = rng.choice(words)
            new = rng.choice(["nan", "inf", "-inf", "1e300", "-1e300", "0", "-1", "1e-300", "x", '"',
                              '""', "18446744073709551616", "4294967297", "99999999999", "1.5",
                              "2", "3", "fluid", "rock", "Atoms", "Masses", "#", "", "1e5"])
            old = parts[k]
            parts[k] = new
            lines[i] = "".join(parts)
            return "\n".join(lines), f"line {i + 1}: token {old!r} -> {new!r}"
        op = "truncate"
    if op == "delete":
        i = rng.randrange(len(lines))
        desc = f"line {i + 1} deleted: {lines[i][:60]!r}"
        del lines[i]
        return "\n".join(lines), desc
    if op == "duplicate":
        i = rng.randrange(len(lines))
        lines.insert(i + 1, lines[i])
        return "\n".join(lines), f"line {i + 1} duplicated: {lines[i][:60]!r}"
    if op == "truncate":
        k = rng.randrange(len(text) + 1)
        return text[:k], f"cut at byte {k} of {len(text)}"
    k = rng.randrange(len(text) + 1)
    junk = rng.choice(["\x00", "\udcff", "\udcb0", "\ufffd", ",", ",,", "\t", "\r", "\r\n", '"', "\ufeff", "-", "e"])
    return text[:k] + junk + text[k:], f"{junk!r} inserted at byte {k}"


# The particle-file target: the tiny test case with its walls read from an exported file.
PARTICLE_FORMATS = ("walls.data", "walls.csv", "walls.xyz")


def particle_case(work, pfsph, fmt):
    """Writes the tiny case reading its walls from `fmt` (exported from the case) into work."""
    tiny = (ROOT / "tests/data/e2e-tiny.toml").read_text()
    src = Path(work) / "tiny.toml"
    src.write_text(tiny)
    subprocess.run([pfsph, "export", "tiny.toml", "--body", "walls", "--out", fmt, "--force"],
                   cwd=work, check=True, capture_output=True)
    head, walls = tiny.split('name = "walls"', 1)
    walls = re.sub(r'shape = "[a-z]+"[^\n]*', f'shape = "file"\nfile = "{{file}}"', walls, count=1)
    walls = re.sub(r"\n(kind|material) = [^\n]*", "", walls) if fmt.endswith(".data") else walls
    if not fmt.endswith(".data"):
        walls = re.sub(r"\nkind = [^\n]*", "", walls)
        walls = walls.replace('material = "wall"', 'kind = "solid"\nmaterial = "wall"')
    return head + 'name = "walls"' + walls


def override_keys(text):
    """(key, value) of the dotted keys `--set` can name in a case: table.key, and body.NAME.key
    (and material, inflow, outflow) for the named array-of-tables entries."""
    keys, table, named = [], "", None
    for line in text.split("\n"):
        code = line.split("#", 1)[0].strip()
        m = re.match(r"^\[\[\s*([A-Za-z_]+)\s*\]\]$", code)
        if m:
            table, named = m.group(1), None
            continue
        m = re.match(r"^\[\s*([A-Za-z_.]+)\s*\]$", code)
        if m:
            table, named = m.group(1), None
            continue
        m = KEY_LINE.match(line)
        if not m or not table:
            continue
        key = m.group(2)
        if key == "name" and table in ("body", "material", "inflow", "outflow"):
            named = m.group(4).strip().strip('"')
            continue
        if table in ("body", "material", "inflow", "outflow") or table.startswith("body."):
            if named:
                keys.append((f"{table.split('.')[0]}.{named}.{key}", m.group(4)))
        else:
            keys.append((f"{table}.{key}", m.group(4)))
    return keys


def random_override(text, rng):
    keys = override_keys(text) or [("time.end", "0.1")]
    key, now = rng.choice(keys)
    kind = rng.randrange(6)
    if kind == 0:  # a key that is not there
        key = rng.choice([key + "x", key.rsplit(".", 1)[0] + ".nosuchkey", "nosuchtable.key", "body.nosuchbody.radius",
                          ".", "..", "a.", ".a", "body..radius", "=", ""])
    value = rng.choice(POOL + ["", " ", "[", "{", '"unterminated', "1 2", "x = 1", "\n", "[1,", "0x", "1e", "--"])
    if kind >= 3:  # the case's own value scaled (most such cases are legal)
        value = scale_number(now, rng) or value
    if kind == 1:
        return f"{key}", f"--set {key} (no '=')"
    return f"{key}={value}", f"--set {key}={value}"


# The restart target: a run of the tiny test case stopped at step 20 (checkpoints every 10
# steps), its directory copied and changed, then continued.
RESTART_FILES = ["case.toml", "overrides.txt", "run.json", "checkpoint.bin", "checkpoint.prev.bin",
                 "series.csv", "snapshots.pvd"]


def restart_base(work, pfsph):
    base = Path(work) / "base-run"
    subprocess.run([pfsph, "run", str(ROOT / "tests/data/e2e-tiny.toml"), "--out", str(base), "--quiet",
                    "--threads", "1", "--set", "time.max_steps=20", "--set", "output.checkpoint_every=10",
                    "--set", "output.snapshot_every=1e-4"], check=True, capture_output=True)
    return base


def mutate_run_dir(d, rng):
    """Changes the run directory d in place; returns the extra restart arguments and a description."""
    op = rng.choice(["set", "set", "case", "overrides", "truncate", "delete", "flip", "json"])
    if op == "set":
        text = (d / "case.toml").read_text()
        sets, desc = [], []
        for _ in range(rng.choice([1, 2])):
            o, dsc = random_override(text, rng)
            sets += ["--set", o]
            desc.append(dsc)
        return sets, " ".join(desc)
    if op == "case":
        text, desc = mutate((d / "case.toml").read_text(), rng)
        (d / "case.toml").write_bytes(text.encode("utf-8", "surrogateescape"))
        return [], "case.toml: " + desc
    if op == "overrides":
        line = rng.choice(["fluid.c=3.0", "fluid.c=-1", "garbage", "=", "particles.dx=1e-4", "time.end=1",
                           "\x00", "body.water.velocity=[1,2]", "nosuch.key=1"])
        with open(d / "overrides.txt", "a") as f:
            f.write(line + "\n")
        return [], f"overrides.txt += {line!r}"
    name = rng.choice(RESTART_FILES)
    f = d / name
    if not f.exists():
        return [], f"{name}: not there"
    data = f.read_bytes()
    if op == "truncate":
        k = rng.randrange(len(data) + 1)
        f.write_bytes(data[:k])
        return [], f"{name} cut at byte {k} of {len(data)}"
    if op == "delete":
        f.unlink()
        return [], f"{name} deleted"
    if op == "flip" and data:
        k = rng.randrange(len(data))
        b = bytearray(data)
        b[k] ^= 1 << rng.randrange(8)
        f.write_bytes(bytes(b))
        return [], f"{name}: a bit of byte {k} flipped"
    # json: run.json's status or step changed
    text = (d / "run.json").read_text()
    new = rng.choice(['"status": "finished"', '"status": "running"', '"status": 7', '"step": -1'])
    text = re.sub(r'"status": "[a-z]+"', new, text, count=1)
    (d / "run.json").write_text(text)
    return [], f"run.json: {new}"


# The analyze target: a short run of the imbibing droplet (snapshots every 2 steps), a file of
# its directory changed, then one `pfsph analyze` on the run or its last snapshot.
ANALYSES = [["contact-angle", "{run}"], ["contact-angle", "{snap}"], ["droplet-pressure", "{snap}"],
            ["velocity-bands", "{snap}", "--plane", "0", "--edges", "0,2e-4,1e-3"], ["infiltration", "{run}"],
            ["head-profile", "{run}"], ["head-profile", "{snap}"], ["front", "{run}"], ["sliding", "{run}"]]


def analyze_base(work, pfsph):
    base = Path(work) / "base-analyze"
    subprocess.run([pfsph, "run", str(ROOT / "cases/droplet-imbibition.toml"), "--out", str(base), "--quiet",
                    "--threads", "1", "--set", "time.max_steps=12", "--set", "time.end=0",
                    "--set", "output.snapshot_every=1e-9", "--set", "output.checkpoint_every=0"],
                   check=True, capture_output=True)
    return base


def mutate_analyze_dir(d, rng):
    snaps = sorted((d / "snapshots").glob("*.vtu"))
    f = rng.choice(snaps[-2:] + [d / "snapshots.pvd", d / "series.csv", d / "run.json", d / "case.toml"])
    data = bytearray(f.read_bytes())
    op = rng.choice(["flip", "flip", "truncate", "insert", "digit", "digit"])
    rel = f.relative_to(d)
    if op == "flip" and data:
        k = rng.randrange(len(data))
        data[k] ^= 1 << rng.randrange(8)
        desc = f"{rel}: a bit of byte {k} flipped"
    elif op == "truncate":
        k = rng.randrange(len(data) + 1)
        del data[k:]
        desc = f"{rel} cut at byte {k} of {len(f.read_bytes())}"
    elif op == "insert":
        k = rng.randrange(len(data) + 1)
        data[k:k] = rng.choice([b"\x00", b"\xff", b"<", b'"', b"9999999999", b"-1", b"nan"])
        desc = f"{rel}: bytes inserted at {k}"
    else:  # a number of the text (an XML attribute, a CSV field) changed
        head = bytes(data[:4096])
        nums = [m for m in re.finditer(rb"-?[0-9]+(\.[0-9]+)?(e-?[0-9]+)?", head)]
        if not nums:
            return f"{rel}: no number to change"
        m = rng.choice(nums)
        new = rng.choice([b"0", b"-1", b"1", b"18446744073709551615", b"4294967296", b"1e300", b"nan", b"2"])
        data[m.start():m.end()] = new
        desc = f"{rel}: {m.group().decode()!r} -> {new.decode()!r} at byte {m.start()}"
    f.write_bytes(bytes(data))
    return desc


def limit(memory_mib):
    def f():
        b = memory_mib << 20
        resource.setrlimit(resource.RLIMIT_AS, (b, b))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    return f


def run(cmd, cwd, time_limit, memory_mib):
    try:
        r = subprocess.run(cmd, cwd=cwd, capture_output=True, timeout=time_limit,
                           preexec_fn=limit(memory_mib), env={**os.environ, "OMP_NUM_THREADS": "1"})
        return r.returncode, r.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        return "timeout", (e.stderr or b"").decode("utf-8", "replace")


# A warning that says the case is slow (pfsph warns before it builds): a timeout after it is
# the case's cost, which the user was told of, not a hang.
SLOW_WARNINGS = ["times as many as at h = 3.42 dx"]


def judge(what, rc, err, case_name, ok_codes):
    if rc == "timeout":
        if any(w in err for w in SLOW_WARNINGS):
            return None
        return f"{what}: no answer within the time limit"
    if rc not in ok_codes:
        return f"{what}: exit {rc}" + (f" (signal {-rc})" if isinstance(rc, int) and rc < 0 else "")
    if rc == 2:
        names = case_name if isinstance(case_name, tuple) else (case_name,)
        if not any(n in err for n in names):
            return f"{what}: refused without naming the case file" + (" or the particle file" if len(names) > 1 else "")
        for m in LIBRARY_MESSAGES:
            if m in err:
                return f"{what}: a library's message ({m!r})"
    return None


def progress(t, trials, findings):
    if (t + 1) % 50 == 0:
        print(f"fuzz: {t + 1}/{trials} trials, {findings} findings", file=sys.stderr, flush=True)


def dir_trial(a, pfsph, work, base, t, rng, counts):
    """One trial of the restart or analyze target on a copy of the base run: 1 if it found
    something (printed, and the directory kept with --keep), else 0."""
    d = Path(work) / f"{a.target}{t:05d}"
    shutil.copytree(base, d)
    if a.target == "analyze":
        desc = mutate_analyze_dir(d, rng)
        snap = sorted((d / "snapshots").glob("*.vtu"))[-1]
        args = [x.replace("{run}", d.name).replace("{snap}", str(snap.relative_to(work)))
                for x in rng.choice(ANALYSES)]
        cmd, what, ok_codes = [pfsph, "analyze"] + args, "analyze " + args[0], (0, 2)
        desc += f"] command=[{' '.join(args)}"
        names = (d.name, " --")  # (a refusal names the run or its file, or the option that would fix it)
    else:
        sets, desc = mutate_run_dir(d, rng)
        cmd = [pfsph, "run", "--restart", d.name, "--threads", "1", "--quiet"] + sets + ["--set", "time.max_steps=25"]
        what, ok_codes, names = "restart", (0, 2, 3), (d.name, "e2e-tiny.toml")
    rc, err = run(cmd, work, a.time_limit, a.memory_mib)
    problem = judge(what, rc, err, names, ok_codes)
    counts["accepted" if rc == 0 else "refused"] += problem is None
    if problem:
        tail = " | ".join(l for l in err.strip().splitlines()[-3:])
        print(f"fuzz: FINDING trial={t} mutation=[{desc}] {problem}: {tail[:400]}", flush=True)
        if a.keep:
            shutil.copytree(d, Path(a.keep) / d.name, dirs_exist_ok=True)
    shutil.rmtree(d)
    return 1 if problem else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pfsph", required=True)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per command")
    ap.add_argument("--memory-mib", type=int, default=4096, help="address-space limit per command")
    ap.add_argument("--steps", type=int, default=3, help="steps of the run of an accepted case")
    ap.add_argument("--keep", help="directory for the case files of the findings")
    ap.add_argument("--target", choices=["cases", "particles", "sets", "restart", "analyze"], default="cases",
                    help="mutate the case files, a particle file a case reads, give a random --set, "
                         "change a run's directory and continue it, or change a run's output and analyze it")
    a = ap.parse_args()
    pfsph = str(Path(a.pfsph).resolve())
    rng = random.Random(a.seed)
    files = seeds()
    findings = 0
    counts = {"refused": 0, "accepted": 0, "slow": 0}
    with tempfile.TemporaryDirectory(prefix="pfsph-fuzz.") as work:
        particle_cases = {}
        if a.target == "particles":
            for fmt in PARTICLE_FORMATS:
                particle_cases[fmt] = (particle_case(work, pfsph, fmt), (Path(work) / fmt).read_text())
        base = {"restart": restart_base, "analyze": analyze_base}.get(a.target, lambda w, p: None)(work, pfsph)
        for t in range(a.trials):
            if a.target in ("analyze", "restart"):
                findings += dir_trial(a, pfsph, work, base, t, rng, counts)
                progress(t, a.trials, findings)
                continue
            name = f"fuzz{t:05d}.toml"
            case = Path(work) / name
            extra = None
            sets = []
            if a.target == "sets":
                seed_file = rng.choice(files)
                text = seed_file.read_text()
                sets, desc = [], []
                for _ in range(rng.choice([1, 1, 2, 3])):
                    o, d = random_override(text, rng)
                    sets += ["--set", o]
                    desc.append(d)
                desc = " ".join(desc)
            elif a.target == "cases":
                seed_file = rng.choice(files)
                text, desc = mutate(seed_file.read_text(), rng)
            else:
                fmt = rng.choice(PARTICLE_FORMATS)
                template, original = particle_cases[fmt]
                seed_file = Path(work) / fmt
                ptext, desc = mutate_particle_file(original, rng)
                extra = Path(work) / f"fuzz{t:05d}{Path(fmt).suffix}"
                extra.write_bytes(ptext.encode("utf-8", "surrogateescape"))
                text = template.replace("{file}", extra.name)
            case.write_bytes(text.encode("utf-8", "surrogateescape"))
            rc, err = run([pfsph, "check", name, "--threads", "1"] + sets, work, a.time_limit, a.memory_mib)
            problem = judge("check", rc, err, name if extra is None else (name, extra.name), (0, 2))
            if problem is None and rc == "timeout":
                counts["slow"] += 1
                print(f"fuzz: slow (warned) trial={t} mutation=[{desc}]", flush=True)
            elif problem is None and rc == 0:
                counts["accepted"] += 1
                out = Path(work) / f"run{t:05d}"
                rc, err = run([pfsph, "run", name, "--threads", "1", "--out", out.name, "--quiet"] + sets + [
                               "--set", f"time.max_steps={a.steps}", "--set", "time.end=0",
                               "--set", "output.checkpoint_every=0"],
                              work, a.time_limit, a.memory_mib)
                problem = judge("run", rc, err, name if extra is None else (name, extra.name), (0, 2, 3))
                shutil.rmtree(out, ignore_errors=True)
            elif problem is None:
                counts["refused"] += 1
            if problem:
                findings += 1
                tail = " | ".join(l for l in err.strip().splitlines()[-3:])
                origin = seed_file.relative_to(ROOT) if a.target != "particles" else seed_file.name
                print(f"fuzz: FINDING trial={t} seed={origin} mutation=[{desc}] "
                      f"{problem}: {tail[:400]}", flush=True)
                if a.keep:
                    Path(a.keep).mkdir(parents=True, exist_ok=True)
                    shutil.copy(case, Path(a.keep) / name)
                    if extra is not None:
                        shutil.copy(extra, Path(a.keep) / extra.name)
            case.unlink()
            if extra is not None:
                extra.unlink()
            progress(t, a.trials, findings)
    print(f"fuzz: trials={a.trials} seed={a.seed} refused={counts['refused']} accepted={counts['accepted']} "
          f"slow_warned={counts['slow']} findings={findings}")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
