#!/usr/bin/env python3
"""Markdown table of samebed_rounds.sh output: python3 rounds_table.py rounds.txt"""
import re, statistics, sys
txt = open(sys.argv[1]).read().split("\n")
rounds, cur = [], None
for l in txt:
    if l.startswith("== round"):
        cur = {"round": int(l.split()[2]), "start": l.split()[3], "load_y": l.split("load average:")[1].strip()}
        rounds.append(cur)
    elif l.startswith("RESULT samebed_yade"):
        g = dict(re.findall(r"(\w+)=(\S+)", l))
        cur.update(y=float(g["clump_steps_per_cpu_s"]), ycpu=float(g["cpu_s"]), ycon=int(g["contacts_end"]), ycon0=int(g["contacts_after_warm"]), dt=g["dt"], ydate=g["date"])
        cur["ysplit"] = re.search(r"contacts_end=\d+ \((.*?)\)", l).group(1)
    elif l.startswith("sypka start"):
        cur["load_s"] = l.split("load average:")[1].strip()
    elif l.startswith("RESULT samebed_sypka"):
        g = dict(re.findall(r"(\w+)=(\S+)", l))
        cur.update(s=float(g["clump_steps_per_cpu_s"]), scpu=float(g["cpu_long"]) - float(g["cpu_short"]), scl=g["cpu_long"], scs=g["cpu_short"], scon=int(g["contacts_end"]), scon0=int(g["contacts_after_warm"]), sdate=g["date"])
print("| round | Yade start (UTC) | load (1/5/15 min) | Yade CPU s | Yade clump-steps/CPU-s | Yade contacts (warm / end) | Sypka end (UTC) | load | Sypka CPU s (long − short) | Sypka clump-steps/CPU-s | Sypka contacts (warm / end) | Sypka/Yade |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rounds:
    if "s" not in r: continue
    r["ratio"] = r["s"] / r["y"]
    print(f"| {r['round']} | {r['start'][11:]} | {r['load_y']} | {r['ycpu']:.2f} | {r['y']:.4g} | {r['ycon0']} / {r['ycon']} | {r['sdate'][11:]} | {r['load_s']} | {r['scl']} − {r['scs']} = {r['scpu']:.2f} | {r['s']:.4g} | {r['scon0']} / {r['scon']} | {r['ratio']:.2f} |")
ok = [r for r in rounds if "ratio" in r]
print(f"\nmedian: Yade {statistics.median(r['y'] for r in ok):.4g}, Sypka {statistics.median(r['s'] for r in ok):.4g} clump-steps/CPU-s; "
      f"ratio Sypka/Yade median {statistics.median(r['ratio'] for r in ok):.2f} (range {min(r['ratio'] for r in ok):.2f}–{max(r['ratio'] for r in ok):.2f}) over {len(ok)} rounds")
