# Counts the fast path's kernel evaluations per specular mip (issue 10): a re-implementation of
# plan::fast::FastLevel::tile_runs (its own face orientation; counts do not depend on it),
# load-independent where wall times on a shared machine are not. Usage: python3 scripts/fast-cost.py FACE [POINT...]
import numpy as np, math, sys
def face_dir(f,a,b):
    # cube face directions (any consistent convention works for counting)
    one=np.ones_like(a)
    return [np.stack([one,-b,-a],-1),np.stack([-one,-b,a],-1),np.stack([a,one,b],-1),np.stack([a,-one,-b],-1),np.stack([a,-b,one],-1),np.stack([-a,-b,-one],-1)][f]
def morton(i,j):
    def spread(v):
        x=v.astype(np.int64)&0xffff
        x=(x|(x<<8))&0x00ff00ff; x=(x|(x<<4))&0x0f0f0f0f; x=(x|(x<<2))&0x33333333; return (x|(x<<1))&0x55555555
    return spread(i)|(spread(j)<<1)
def level_dirs(n):
    d=np.zeros((6*n*n,3)); ii,jj=np.meshgrid(np.arange(n),np.arange(n),indexing='xy')
    for f in range(6):
        a=2*(ii+0.5)/n-1; b=2*(jj+0.5)/n-1; v=face_dir(f,a,b); v/=np.linalg.norm(v,axis=-1,keepdims=True)
        d[f*n*n+morton(ii,jj).ravel()]=v.reshape(-1,3)
    return d
def plan(face,knobs):
    per_lobe,cone_l,far_ratio,min_near,seg=knobs
    sizes=[];n=face;M=int(math.log2(face//16))+1
    levels=[]
    for m in range(1,M):
        r=m/(M-1); alpha=r*r; size=face>>m; lobe=2*max(alpha,1e-4)
        want=math.ceil(math.pi/2*per_lobe/lobe); floor=math.ceil(min_near*256*2**(-4*r))
        near=max(want,floor); near=1<<(near-1).bit_length(); near=min(max(near,16),face)
        cone=cone_l*lobe
        if cone>=math.pi/2: far=near; allnear=True
        else: far=min(max(near//far_ratio,16),near); allnear=False
        levels.append((size,near,far,cone,allnear,alpha))
    top=max(l[1] for l in levels); top=max(top,32)
    sizes=[]; s=top
    while True:
        sizes.append(s)
        if s<=8: break
        s//=2
    return levels,sizes
DIRS={}
def count(size,near,far,cone,allnear,sizes):
    idx=lambda n: min(int(math.log2(sizes[0]//max(min(n,sizes[0]),8))),len(sizes)-1)
    kn=idx(near); kf=max(idx(far),kn); kc=len(sizes)-1
    for s in sizes:
        if s not in DIRS: DIRS[s]=level_dirs(s)
    t=min(8,size); ps=size//t; total=0
    for f in range(6):
        for tj in range(ps):
            for ti in range(ps):
                a0,a1=2*ti*t/size-1,2*(ti+1)*t/size-1; b0,b1=2*tj*t/size-1,2*(tj+1)*t/size-1
                c=face_dir(f,np.array(0.5*(a0+a1)),np.array(0.5*(b0+b1))); c=c/np.linalg.norm(c)
                rad=0
                for a,b in [(a0,b0),(a1,b0),(a0,b1),(a1,b1)]:
                    v=face_dir(f,np.array(a),np.array(b)); v=v/np.linalg.norm(v); rad=max(rad,math.acos(min(1,max(-1,c@v))))
                drop=-math.sin(rad)
                alive=np.ones(6*sizes[kc]**2,bool); emitted=0
                for l in range(kc,kn-1,-1):
                    cosd=DIRS[sizes[l]]@c
                    if l<=kn: rc=2
                    elif allnear or l<kf: rc=-2
                    else:
                        reach=cone*2**(l-kf)+rad; rc=-2 if reach>=math.pi else math.cos(reach)
                    ref=alive&(cosd>rc)
                    emitted+=np.count_nonzero(alive&~ref&(cosd>drop))
                    if l>kn: alive=np.repeat(ref,4)
                total+=emitted*t*t
    return total
pts={'draft':(2,2,8,0,1),'default':(4,3,4,0.5,1),'high':(4,3,4,1,2),'ring-2':(4,2,2,0.5,1),'lean-3':(3,2,4,0.5,1),'cone=2':(4,2,4,0.5,1),'min-near=0':(4,3,4,0,1),'mid':(3,3,4,0.5,2),'far-ratio=8':(4,3,8,0.5,1),'far-ratio=2':(4,3,2,0.5,1),'lean':(2,2,8,0.5,1),'thin':(3,3,4,0.25,1)}
face=int(sys.argv[1]) if len(sys.argv)>1 else 256
for name in (sys.argv[2:] or pts):
    lv,sizes=plan(face,pts[name])
    per=[count(*l[:5],sizes)/1e6 for l in lv]
    print(name, 'Mevals per mip', ' '.join('%.0f'%p for p in per), 'total %.0f'%sum(per), [(l[1],l[2]) for l in lv])
