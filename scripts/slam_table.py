#!/usr/bin/env python3
# The SLAM table of models/README.md from scripts/release.sh's runs: per model, sequence and mode, the
# network fit and the depth after GBA against the linear fill of the map points (metrics.md).
# Usage: python3 scripts/slam_table.py out/release/slam
import json,re,sys,glob,os
root=sys.argv[1]
rows=[]
def parse(md):
    t=open(md).read()
    def stage(name):
        m=re.search(r'^\| '+re.escape(name)+r' \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|',t,re.M)
        return [x.strip() for x in m.groups()] if m else None
    conf=re.search(r'Confident pixels: ([0-9.]+) %',t)
    f=re.search(r'^\| TSDF of the final depths \|.*\| ([0-9.]+) \|$',t,re.M)
    return stage('linear fill'),stage('network fit'),stage('after GBA'),conf.group(1) if conf else '–',f.group(1) if f else '–'
print('| model | sequence | mode | linear fill RMSE (m) | network fit (m) | fit × linear | after GBA × linear | confident: after GBA / linear fill on them | confident share | mesh F-score (5 cm) |')
print('|---|---|---|---|---|---|---|---|---|---|')
for name,label in (('export','released'),('demo_export','demo recipe')):
  for d in sorted(glob.glob(f'{root}/{name}_rgbd_*')):
    seq=re.search(r'unseen_(\d+)_(\w+)$',d)
    lin,fit,gba,conf,fs=parse(d+'/metrics.md')
    cr = float(gba[3])/float(lin[3]) if gba[3] not in ('–',) else float('nan')
    print(f'| {label} | unseen {seq.group(1)} | {seq.group(2)} | {lin[0]} | {fit[0]} | {fit[5]} | {gba[5]} | {cr:.3f} | {conf} % | {fs} |')
