#!/usr/bin/env python3
# Per-thread CPU of a running process, for docs/performance.md ("CPU at
# 1 kHz"): polls /proc/<pid>/task/*/stat (utime + stime) and status
# (voluntary context switches, i.e. sleeps) until the process ends, then
# prints each thread that lived 5 s or more: its CPU over its observed life
# as % of one core and its sleeps a second.
#   ROTAHRS_BENCH_SECONDS=60 bench_daemon --benchmark_filter=RealtimePath & scripts/thread_cpu.py $!
import os, re, sys, time
pid = sys.argv[1]
hz = os.sysconf('SC_CLK_TCK')
seen = {}  # tid -> [name, t_first, ticks_first, t_last, ticks_last, sleeps_first, sleeps_last]
while os.path.exists(f'/proc/{pid}'):
    now = time.monotonic()
    try:
        tids = os.listdir(f'/proc/{pid}/task')
    except FileNotFoundError:
        break
    for tid in tids:
        try:
            s = open(f'/proc/{pid}/task/{tid}/stat').read()
        except OSError:
            continue
        name = s[s.index('(')+1:s.rindex(')')]
        f = s[s.rindex(')')+2:].split()
        ticks = int(f[11]) + int(f[12])
        try:
            st = open(f'/proc/{pid}/task/{tid}/status').read()
            vol = int(re.search(r'^voluntary_ctxt_switches:\s+(\d+)', st, re.M).group(1))
        except (OSError, AttributeError):
            continue
        if tid not in seen:
            seen[tid] = [name, now, ticks, now, ticks, vol, vol]
        else:
            e = seen[tid]; e[0] = name; e[3] = now; e[4] = ticks; e[6] = vol
    time.sleep(0.25)
base = min(e[1] for e in seen.values()) if seen else 0
for tid, (name, t0, k0, t1, k1, v0, v1) in sorted(seen.items(), key=lambda kv: kv[1][1]):
    if t1 - t0 < 5: continue
    print(f'{name:16s} tid {tid:>7s} start {t0-base:7.1f} s len {t1-t0:6.1f} s cpu {100.0*(k1-k0)/hz/(t1-t0):6.2f} % sleeps/s {(v1-v0)/(t1-t0):7.0f}')
