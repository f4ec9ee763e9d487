#!/usr/bin/env python3
"""How far a per-pixel median background goes on its own: for a project P with frames/ and masks/
(every 8th frame held out, as training does), the median over the training frames of each
pixel where the mask says background, scored (PSNR) against each held-out frame on its
background pixels. Usage: cd P && python3 <repo>/bench/median_background_psnr.py [WIDTH HEIGHT].
Pure Python + ffmpeg (no numpy), so slow: about a minute at 360x270."""
import math
import os
import subprocess
import sys

W, H = (int(sys.argv[1]), int(sys.argv[2])) if len(sys.argv) > 2 else (360, 270)


def raw(path, gray=False):
    fmt='gray' if gray else 'rgb24'
    return subprocess.run(['ffmpeg','-loglevel','error','-i',path,'-vf',f'scale={W}:{H}:flags=area','-f','rawvideo','-pix_fmt',fmt,'-'],capture_output=True).stdout
frames=sorted(f for f in os.listdir('frames') if f.endswith('.png'))
held=[frames[i] for i in range(0,len(frames),8)]
train=[f for f in frames if f not in held]
imgs=[];masks=[]
for f in train:
    imgs.append(raw('frames/'+f)); masks.append(raw('masks/'+f,True))
N=W*H
med=bytearray(3*N)
for p in range(N):
    vals=[[],[],[]]
    for im,m in zip(imgs,masks):
        if m[p]<128:
            for c in range(3): vals[c].append(im[3*p+c])
    for c in range(3):
        v=sorted(vals[c]); med[3*p+c]=v[len(v)//2] if v else 0
for f in held:
    im=raw('frames/'+f); m=raw('masks/'+f,True)
    se=0;seb=0;nb=0
    for p in range(N):
        for c in range(3):
            d=(im[3*p+c]-med[3*p+c])/255.0
            if m[p]<128: seb+=d*d; nb+=1
    print(f, 'bg-only PSNR of median image over background pixels', -10*math.log10(seb/nb))
