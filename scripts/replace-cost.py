#!/usr/bin/env python3
"""What replacing a 40 MB output costs on this file system (docs/performance.md, "The critical
path"): renaming the new file over the old one, against swapping the two names with
renameat2(RENAME_EXCHANGE) and removing the old file, and against renaming the old file away
first. Run it in the directory to measure (it writes and removes `dst`, `tmp`, `old`):

    cd out && python3 ../scripts/replace-cost.py

Linux only (renameat2 through glibc by ctypes); prints seconds per step, four rounds.
"""
import ctypes
import os
import time

AT_FDCWD = -100
RENAME_EXCHANGE = 2
libc = ctypes.CDLL("libc.so.6", use_errno=True)
DATA = os.urandom(1 << 20) * 40


def write(path):
    with open(path, "wb") as f:
        f.write(DATA)


def rename_over():
    write("dst")
    write("tmp")
    t = time.perf_counter()
    os.rename("tmp", "dst")
    return (time.perf_counter() - t,)


def exchange_then_remove():
    write("dst")
    write("tmp")
    t = time.perf_counter()
    if libc.renameat2(AT_FDCWD, b"tmp", AT_FDCWD, b"dst", RENAME_EXCHANGE) != 0:
        raise OSError(ctypes.get_errno(), "renameat2(RENAME_EXCHANGE)")
    t2 = time.perf_counter()
    os.unlink("tmp")
    return t2 - t, time.perf_counter() - t2


def away_then_remove():
    write("dst")
    write("tmp")
    t = time.perf_counter()
    os.rename("dst", "old")
    os.rename("tmp", "dst")
    t2 = time.perf_counter()
    os.unlink("old")
    return t2 - t, time.perf_counter() - t2


try:
    for _ in range(4):
        a = rename_over()
        b = exchange_then_remove()
        c = away_then_remove()
        print(
            "rename over %.4f s | exchange %.4f + remove %.4f s | away %.4f + remove %.4f s"
            % (a[0], b[0], b[1], c[0], c[1])
        )
finally:
    for p in ("dst", "tmp", "old"):
        if os.path.exists(p):
            os.unlink(p)
