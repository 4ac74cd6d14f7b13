#!/usr/bin/env python3
# Per combination of a study summary (summary.md): the efficiency table's median and range of the
# spread-to-sigma ratio, and the intrinsic whose mean signed error is furthest from zero in standard
# errors of the mean (docs/studies.md). usage: scripts/bias_check.py SUMMARY.md
import sys,re,math,collections
rows=[l for l in open(sys.argv[1]) if l.startswith('| ') and 'method joint' in l and l.count("|")==8]
by=collections.defaultdict(list)
for l in rows:
    c=[x.strip() for x in l.strip().strip('|').split('|')]
    comb,par,n,mean,std,sig,ratio=c
    try: n=int(n);mean=float(mean);std=float(std);ratio=float(ratio)
    except: continue
    by[comb].append((par,n,mean,std,ratio))
for comb,v in by.items():
    rs=sorted(r[4] for r in v); med=rs[len(rs)//2]
    intr=[(p,m/(s/math.sqrt(n)) if s>0 else 0) for p,n,m,s,r in v if re.search(r'_(fx|fy|cx|cy)$',p)]
    worst=max(intr,key=lambda x:abs(x[1])) if intr else None
    print(f"{comb}: {len(v)} params, n={v[0][1]}, ratio median {med:.3f} range {rs[0]:.3f}-{rs[-1]:.3f}; worst intrinsic bias {worst[0]} {worst[1]:+.2f} SE")
