#!/usr/bin/env python3
# Per combination of a study summary (summary.md): the efficiency table's pooled, median and range of
# the spread-to-sigma ratio, the ratios outside 0.8-1.2, the band one ratio falls in by chance (95%)
# when the sigmas are right, and the intrinsic (and the parameter) whose mean signed error is furthest
# from zero in standard errors of the mean (docs/studies.md). usage: scripts/bias_check.py SUMMARY.md
import collections
import math
import re
import sys


def chi2_quantile(p, k):
    # Wilson-Hilferty: good to about 1% of the quantile for k >= 10 (no scipy on a bare machine).
    z = {0.025: -1.959964, 0.975: 1.959964}[p]
    return k * (1 - 2 / (9 * k) + z * math.sqrt(2 / (9 * k))) ** 3


rows = [l for l in open(sys.argv[1]) if l.startswith('| ') and l.count('|') == 8]
by = collections.defaultdict(list)
for l in rows:
    c = [x.strip() for x in l.strip().strip('|').split('|')]
    comb, par, n, mean, std, sig, ratio = c
    try:
        n = int(n); mean = float(mean); std = float(std); ratio = float(ratio)
    except ValueError:
        continue  # the header
    by[comb].append((par, n, mean, std, ratio))
for comb, v in by.items():
    rs = sorted(r[4] for r in v)
    med = rs[len(rs) // 2]
    pooled = math.sqrt(sum(r * r for r in rs) / len(rs))
    n = v[0][1]
    bias = [(p, m / (s / math.sqrt(k)) if s > 0 else 0) for p, k, m, s, r in v]
    intr = [b for b in bias if re.search(r'_(fx|fy|cx|cy)$', b[0])]
    worst_intr = max(intr, key=lambda x: abs(x[1])) if intr else None
    worst = max(bias, key=lambda x: abs(x[1]))
    outside = [f"{p} {r:.3f}" for p, k, m, s, r in v if r < 0.8 or r > 1.2]
    line = f"{comb}: {len(v)} params, n={n}, ratio pooled {pooled:.3f} median {med:.3f} range {rs[0]:.3f}-{rs[-1]:.3f}"
    if n > 10:
        lo, hi = (math.sqrt(chi2_quantile(p, n - 1) / (n - 1)) for p in (0.025, 0.975))
        line += f" (one ratio by chance, 95%: {lo:.2f}-{hi:.2f})"
    line += f"; outside 0.8-1.2: {', '.join(outside) if outside else 'none'}"
    if worst_intr:
        line += f"; worst intrinsic bias {worst_intr[0]} {worst_intr[1]:+.2f} SE"
    line += f"; worst bias {worst[0]} {worst[1]:+.2f} SE"
    print(line)
