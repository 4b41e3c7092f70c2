#!/usr/bin/python3
"""validate_restart.py: the restart demonstration of docs/restart.md.

For each case and thread count: an uninterrupted `sphsoil run`, then a run
killed with SIGKILL at N random moments and resumed each time with
`sphsoil resume` until it finishes; every dataset and attribute of the two
result files must be equal (h5diff, exact).  One kill in four waits for a
checkpoint write to start (the temporary file OUT.ckpt.tmp to appear) and
kills at once, so that some kills land inside a checkpoint write; a kill
after which OUT.ckpt.tmp is left behind is counted as one.

usage: validate_restart.py [--bin build/sphsoil] [--kills 20] [--threads 1,2]
                           [--seed 1] [--wall-interval 1] CASE.json...
Exit 0 when every case gives equal results.
"""
import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def run(cmd):
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return p.returncode, time.monotonic() - t0, p.stderr


def one(args, case, threads, rng, work):
    name = os.path.splitext(os.path.basename(case))[0]
    ref = os.path.join(work, f"{name}-t{threads}-ref.h5")
    out = os.path.join(work, f"{name}-t{threads}.h5")
    ckpt = out[:-3] + ".ckpt"
    rc, wall_ref, err = run([args.bin, "run", case, "-o", ref, "--threads", str(threads), "--quiet"])
    if rc != 0:
        print(f"{name}: the uninterrupted run failed ({rc}): {err}")
        return False
    kills = in_write = restarts_from_zero = 0
    wall_total = 0.0
    first = True
    while True:
        if first or not os.path.exists(ckpt):
            cmd = [args.bin, "run", case, "-o", out, "--threads", str(threads), "--quiet",
                   "--checkpoint-wall", str(args.wall_interval)]
            if not first:
                restarts_from_zero += 1
        else:
            cmd = [args.bin, "resume", out, "--threads", str(threads), "--quiet"]
        first = False
        t0 = time.monotonic()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if kills < args.kills:
            if kills % 4 == 3:
                # wait for a checkpoint write to begin, then kill inside it
                deadline = t0 + 4 * args.wall_interval + 5
                while p.poll() is None and not os.path.exists(ckpt + ".tmp") and \
                        time.monotonic() < deadline:
                    time.sleep(0.0005)
            else:
                delay = rng.uniform(0.2, 2.5 * args.wall_interval)
                while p.poll() is None and time.monotonic() - t0 < delay:
                    time.sleep(0.01)
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
                p.wait()
                wall_total += time.monotonic() - t0
                kills += 1
                if os.path.exists(ckpt + ".tmp"):
                    in_write += 1
                continue
        _, err = p.communicate()
        wall_total += time.monotonic() - t0
        if p.returncode != 0:
            print(f"{name}: {' '.join(cmd)} exited {p.returncode}: {err}")
            return False
        break
    d = subprocess.run(["h5diff", ref, out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True)
    same = d.returncode == 0
    print(f"{name} threads {threads}: {kills} kills ({in_write} inside a checkpoint write, "
          f"{restarts_from_zero} before the first checkpoint), uninterrupted {wall_ref:.1f} s, "
          f"interrupted in all {wall_total:.1f} s: "
          + ("every frame, series and attribute EQUAL (h5diff)" if same else
             "DIFFERENT:\n" + d.stdout[:2000]))
    for f in (ref, out):
        for g in (f, f[:-3] + ".xmf"):
            if os.path.exists(g):
                os.remove(g)
    return same


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/sphsoil")
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--wall-interval", type=float, default=1.0)
    ap.add_argument("cases", nargs="+")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    work = tempfile.mkdtemp(prefix="sphsoil-restart-")
    ok = True
    try:
        for case in args.cases:
            for t in args.threads.split(","):
                ok &= one(args, case, int(t), rng, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("validate-restart:", "PASSED" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
