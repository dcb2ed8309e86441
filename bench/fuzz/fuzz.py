#!/usr/bin/env python3
"""CLI mutation fuzzing of every hybridmap reader (run through bench/fuzz.sh).

Makes the seeds with the binary (seeds.py), then per reader runs CASES mutated inputs
(mutate.py) through the command that reaches the reader (readers.py), each in its own
process group under a time limit, and classifies each run:
  ok            exit 0
  clear error   another exit code, no panic (the message is the reader's business)
  panic         exit 101 or `panicked at` in stderr
  signal        killed by a signal (SIGSEGV, SIGABRT: a stack overflow, an allocation the
                address-space safety net refused, ...)
  hang          not done after TIMEOUT seconds (its process group is killed)
  over-memory   peak RSS above MEM_MIB (counted besides the outcome), or an allocation
                failure against the address-space safety net
Panics, signals, hangs and over-memory runs are findings: the input is kept as
OUT/findings/<reader>/<case>.<ext> with <case>.txt beside it (command to reproduce, exit
status, peak RSS, time, stderr tail). Every case is listed in OUT/cases.tsv (with the last line of its stderr); the table is
also written to OUT/summary.txt. Exit status 1 if there is any finding.

Cases are deterministic: case i of a reader draws its mutation from Random("SEED/reader/i").
"""

import argparse
import hashlib
import concurrent.futures
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mutate import mutate  # noqa: E402
from readers import READERS, prepare, select, variant  # noqa: E402
from run import limit, run  # noqa: E402
from seeds import make_seeds  # noqa: E402

FINDINGS = ("panic", "signal", "hang")
RECHECK_MAX = 20  # hangs run again alone at the end (the first ones)
STDERR_HEAD = 60  # lines of a long stderr kept in a finding's .txt: its head (the panic
STDERR_TAIL = 20  # message, the top frames) and its tail


def parse_args():
    a = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    a.add_argument("--bin", required=True, help="the binary to run (a private copy)")
    a.add_argument("--shown-bin", help="the binary to name in the reproduction commands")
    a.add_argument("--repo", required=True, help="the repository (for the embedded office world)")
    a.add_argument("--work", required=True, help="scratch directory for the cases")
    a.add_argument("--out", required=True, help="seeds, findings, cases.tsv, summary.txt")
    a.add_argument("--cases", type=int, default=200, help="cases per reader")
    a.add_argument("--readers", default="", help="space-separated reader names (default: all)")
    a.add_argument("--seed", type=int, default=1)
    a.add_argument("--jobs", type=int, default=2)
    a.add_argument("--timeout", type=float, default=30.0, help="seconds per case")
    a.add_argument("--mem-mib", type=int, default=1024, help="peak RSS above this is a finding")
    a.add_argument("--as-gib", type=int, default=8, help="address-space safety net per process")
    a.add_argument("--recheck", type=float, default=4,
                   help="run each hang again alone with this many times the limit (0: no)")
    return a.parse_args()


class Fuzz:
    def __init__(self, args):
        self.a = args
        self.bin = os.path.abspath(args.bin)
        self.shown = args.shown_bin or self.bin
        self.out = os.path.abspath(args.out)
        self.seeds = os.path.join(self.out, "seeds")
        self.findings = os.path.join(self.out, "findings")
        self.cases_dir = os.path.join(os.path.abspath(args.work), "cases")
        self.repo = os.path.abspath(args.repo)
        self.live = set()
        self.data = {}
        self.identity = self.binary_identity()

    def binary_identity(self):
        """The binary's sha256, its build time and the repository's HEAD, for the record."""
        h = hashlib.sha256()
        with open(self.bin, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        built = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(os.path.getmtime(self.bin)))
        head = subprocess.run(["git", "-C", self.repo, "log", "-1", "--format=%h %s"],
                              capture_output=True, text=True).stdout.strip()
        return "%s (sha256 %s, built %s; repository at %s)" % (
            self.shown, h.hexdigest()[:16], built, head or "?")

    def seed_bytes(self, path):
        if path not in self.data:
            with open(os.path.join(self.seeds, path), "rb") as f:
                self.data[path] = f.read()
        return self.data[path]

    def case(self, reader, i, seed_variant=None):
        """Runs case i of `reader`, or its seed of index `seed_variant` unmutated; returns a
        record."""
        rng = random.Random("%d/%s/%d" % (self.a.seed, reader, i))
        kind, seed, ext, profile = variant(reader, rng, seed_variant)
        data, label = self.seed_bytes(seed), "seed"
        mutated = seed_variant is None
        if mutated:
            try:
                data, label = mutate(data, profile, rng)
            except Exception:  # a harness bug: say so, and fuzz on with a bit flip
                traceback.print_exc()
                print("warning: mutation of %s case %d failed; a bit flip instead" % (reader, i),
                      file=sys.stderr)
                data, label = bytearray(data), "bitflip-fallback"
                data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
                data = bytes(data)
        name = "%05d-%s" % (i, re.sub(r"[^A-Za-z0-9+_-]", "", label)[:48])
        case_dir = os.path.join(self.cases_dir, "%s-%05d%s" % (reader, i, "" if mutated else "-seed"))
        os.makedirs(case_dir)
        try:
            c = prepare(reader, kind, seed, ext, name, data, case_dir, self.seeds)
            for comp, src in c.companions.items():
                os.symlink(src, os.path.join(case_dir, comp))
            r = run([self.bin] + c.argv, os.path.join(case_dir, "stderr.txt"), self.a.timeout, self.live)
            rec = {"reader": reader, "case": name, "seed": seed, "code": r.code,
                   "rss_mib": r.maxrss_kib / 1024.0, "seconds": r.seconds}
            panic = r.code == 101 or b"panicked at" in r.stderr
            if r.timed_out:
                rec["outcome"] = "hang"
            elif panic:
                rec["outcome"] = "panic"
            elif r.code < 0:
                rec["outcome"] = "signal"
            elif r.code == 0:
                rec["outcome"] = "ok"
            else:
                rec["outcome"] = "error"
            rec["silent"] = rec["outcome"] == "error" and not r.stderr.strip()
            last = r.stderr.strip().splitlines()[-1:] or [b""]
            rec["message"] = re.sub(r"\s+", " ", last[0].decode("utf-8", "replace"))[:300]
            alloc = re.search(rb"memory allocation of \d+ bytes failed", r.stderr)
            rec["overmem"] = r.maxrss_kib > self.a.mem_mib * 1024 or alloc is not None
            rec["finding"] = rec["outcome"] in FINDINGS or rec["overmem"]
            if rec["finding"] and mutated:
                rec["path"] = self.keep(reader, i, c, case_dir, rec, r, kind)
            return rec
        finally:
            shutil.rmtree(case_dir, ignore_errors=True)

    def keep(self, reader, i, c, case_dir, rec, r, kind):
        """Copies a finding's input (and what it needs) to findings/<reader>/, writes the
        .txt beside it; returns the input's path."""
        where = os.path.join(self.findings, reader)
        os.makedirs(where, exist_ok=True)
        for f in c.kept:
            shutil.copy(os.path.join(case_dir, f), where)
        for comp, src in c.companions.items():
            if not os.path.exists(os.path.join(where, comp)):
                shutil.copy(src, os.path.join(where, comp))
        text = r.stderr.decode("utf-8", "replace")
        alloc = re.search(r"memory allocation of (\d+) bytes failed", text)
        if r.timed_out:
            what = "hang: still running after %g s, process group killed" % self.a.timeout
        elif rec["outcome"] == "panic":
            what = "panic (exit %d)" % r.code
        elif r.code < 0:
            what = "killed by signal %s" % signal.Signals(-r.code).name
        elif rec["outcome"] == "error":
            what = "clear error (exit %d)" % r.code
        else:
            what = "ok (exit 0)"
        if alloc:
            what += "; over memory: an allocation of %s bytes (%.1f GiB) failed (address-space safety net %d GiB)" % (
                alloc.group(1), int(alloc.group(1)) / 2.0**30, self.a.as_gib)
        elif rec["overmem"]:
            what += "; over memory: peak RSS %.0f MiB above the %d MiB limit" % (rec["rss_mib"], self.a.mem_mib)
        lines = [l[:400] for l in text.splitlines()]
        if len(lines) > STDERR_HEAD + STDERR_TAIL:
            shown = "stderr (first %d and last %d of %d lines):\n%s\n[...]\n%s" % (
                STDERR_HEAD, STDERR_TAIL, len(lines), "\n".join(lines[:STDERR_HEAD]),
                "\n".join(lines[-STDERR_TAIL:]))
        else:
            shown = "stderr (%d lines):\n%s" % (len(lines), "\n".join(lines))
        panic = re.search(r"(thread [^\n]*)?panicked at [^\n]*(\n(?!stack backtrace|note:)[^\n]*){0,3}", text)
        rec["repro"] = c.repro(where, self.bin)
        body = ["reader     %s (seed %s, SEED=%d, case %d)" % (reader, rec["seed"], self.a.seed, i),
                "mutation   %s" % rec["case"].split("-", 1)[1],
                "outcome    %s" % what,
                "exit       %d%s" % (r.code, " (negative: killed by that signal)" if r.code < 0 else ""),
                "peak RSS   %.1f MiB" % rec["rss_mib"],
                "time       %.2f s (limit %g s, %d parallel cases)" % (rec["seconds"], self.a.timeout, self.a.jobs),
                "binary     %s" % self.identity,
                "reproduce  %s" % c.repro(where, self.shown),
                "as run     %s" % " ".join([self.shown] + c.argv)]
        if panic:
            body.append("panic      " + panic.group(0).strip().replace("\n", "\n           "))
        body += ["", shown, ""]
        rec["txt"] = os.path.join(where, rec["case"] + ".txt")
        with open(rec["txt"], "w") as f:
            f.write("\n".join(body))
        return os.path.join(where, c.kept[0])

    def recheck(self, rec):
        """Runs a hang again, alone and with RECHECK times the time limit: slow or stuck?"""
        limit_s = self.a.timeout * self.a.recheck
        scratch = os.path.join(self.cases_dir, "recheck")
        os.makedirs(scratch, exist_ok=True)
        os.environ["TMPDIR"] = scratch  # the reproduction's mktemp
        r = run(["/bin/sh", "-c", rec["repro"]], os.path.join(scratch, "stderr.txt"), limit_s, self.live)
        if r.timed_out:
            note = "still running after %g s alone: stuck, or far too slow" % limit_s
        else:
            note = "alone, done after %.1f s (exit %d, peak RSS %.1f MiB): slow, not stuck" % (
                r.seconds, r.code, r.maxrss_kib / 1024.0)
        shutil.rmtree(scratch, ignore_errors=True)
        with open(rec["txt"]) as f:
            body = f.read().split("\n")
        at = next(k for k, l in enumerate(body) if l.startswith("binary"))
        body.insert(at, "recheck    " + note)
        with open(rec["txt"], "w") as f:
            f.write("\n".join(body))
        return note

    def check_seeds(self, readers):
        """Every seed must pass unmutated: else the harness, not the reader, is wrong."""
        bad = 0
        for reader in readers:
            for v in range(len(READERS[reader][0])):
                rec = self.case(reader, v, seed_variant=v)
                if rec["outcome"] != "ok" or rec["overmem"]:
                    bad += 1
                    print("warning: seed %s of %s does not pass: %s (exit %d)" % (
                        rec["seed"], reader, rec["outcome"], rec["code"]), file=sys.stderr)
        return bad

    def main(self):
        readers = select(self.a.readers)
        limit(self.a.as_gib << 30, 4 << 30)
        os.environ["RUST_BACKTRACE"] = "1"  # a panic's or an abort's frames, in the .txt
        if os.path.exists(self.findings):
            shutil.rmtree(self.findings)
        os.makedirs(self.cases_dir, exist_ok=True)
        t0 = time.monotonic()
        make_seeds(self.bin, self.seeds, os.path.abspath(self.a.repo))
        os.chdir(self.cases_dir)  # every path is absolute; a stray relative write lands here
        self.check_seeds(readers)
        print("seeds ready in %.1f s (%s); %d cases per reader, SEED=%d, %d jobs, %g s / %d MiB per case" % (
            time.monotonic() - t0, self.seeds, self.a.cases, self.a.seed, self.a.jobs,
            self.a.timeout, self.a.mem_mib), file=sys.stderr)
        rows, found, silent = [], [], 0
        tsv = open(os.path.join(self.out, "cases.tsv"), "w")
        tsv.write("reader\tcase\tseed\toutcome\texit\tover_memory\tpeak_rss_mib\tseconds\t"
                  "stderr_last_line\n")
        pool = concurrent.futures.ThreadPoolExecutor(self.a.jobs)
        try:
            for reader in readers:
                t = time.monotonic()
                row = {"reader": reader, "cases": 0, "ok": 0, "error": 0, "panic": 0, "signal": 0,
                       "hang": 0, "overmem": 0, "rss": 0.0, "secs": 0.0}
                step = max(self.a.cases // 10, 1) if self.a.cases >= 100 else 0
                for rec in pool.map(lambda i: self.case(reader, i), range(self.a.cases)):
                    row["cases"] += 1
                    row[rec["outcome"]] += 1
                    row["overmem"] += rec["overmem"]
                    row["rss"] = max(row["rss"], rec["rss_mib"])
                    row["secs"] = max(row["secs"], rec["seconds"])
                    silent += rec["silent"]
                    tsv.write("%s\t%s\t%s\t%s\t%d\t%d\t%.1f\t%.3f\t%s\n" % (
                        reader, rec["case"], rec["seed"], rec["outcome"], rec["code"], rec["overmem"],
                        rec["rss_mib"], rec["seconds"], rec["message"]))
                    if rec["finding"]:
                        found.append(rec)
                        print("finding: %s%s %s" % (rec["outcome"], " over-memory" if rec["overmem"] else "",
                                                   rec["path"]), file=sys.stderr)
                    if step and row["cases"] % step == 0 and row["cases"] < self.a.cases:
                        print("%s: %d/%d cases, %.0f s" % (reader, row["cases"], self.a.cases,
                                                           time.monotonic() - t), file=sys.stderr)
                tsv.flush()
                print("%s: %d cases in %.1f s" % (reader, row["cases"], time.monotonic() - t), file=sys.stderr)
                rows.append(row)
        except KeyboardInterrupt:
            for pid in list(self.live):
                try:
                    os.killpg(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            pool.shutdown(wait=True, cancel_futures=True)
            print("interrupted", file=sys.stderr)
            return 130
        pool.shutdown()
        tsv.close()
        hangs = [rec for rec in found if rec["outcome"] == "hang"] if self.a.recheck > 0 else []
        for rec in hangs[:RECHECK_MAX]:
            print("recheck %s: %s" % (rec["path"], self.recheck(rec)), file=sys.stderr)
        table = "binary: %s\n" % self.identity
        table += self.table(rows)
        if silent:
            table += "note: %d clear errors had an empty stderr (see cases.tsv)\n" % silent
        table += "findings: %d%s\n" % (len(found), " in %s" % self.findings if found else "")
        for rec in found:
            table += "  %-7s%s %s\n" % (rec["outcome"], " over-memory" if rec["overmem"] else "",
                                        self.shown_path(rec["path"]))
        sys.stdout.write(table)
        with open(os.path.join(self.out, "summary.txt"), "w") as f:
            f.write(table)
        return 1 if found else 0

    def shown_path(self, path):
        """A path relative to the repository if inside it."""
        rel = os.path.relpath(path, self.repo)
        return path if rel.startswith("..") else rel

    @staticmethod
    def table(rows):
        fmt = "%-15s %6s %6s %10s %7s %8s %6s %12s %14s %10s\n"
        out = fmt % ("reader", "cases", "ok", "clear_err", "panics", "signals", "hangs",
                     "over_memory", "max_peak_MiB", "max_time_s")
        total = {"reader": "total", "cases": 0, "ok": 0, "error": 0, "panic": 0, "signal": 0,
                 "hang": 0, "overmem": 0, "rss": 0.0, "secs": 0.0}
        for r in rows + ([total] if len(rows) > 1 else []):
            if r is not total:
                for k in ("cases", "ok", "error", "panic", "signal", "hang", "overmem"):
                    total[k] += r[k]
                total["rss"] = max(total["rss"], r["rss"])
                total["secs"] = max(total["secs"], r["secs"])
            out += fmt % (r["reader"], r["cases"], r["ok"], r["error"], r["panic"], r["signal"],
                          r["hang"], r["overmem"], "%.1f" % r["rss"], "%.2f" % r["secs"])
        return out


def _term(signum, frame):
    raise KeyboardInterrupt


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, _term)
    sys.exit(Fuzz(parse_args()).main())
