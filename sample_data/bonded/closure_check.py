# Closure check of a bonded (or faceted) run file, per frame with p > 0 (usage: closure_check.py run.h5):
# applied radial stress of group (5) vs p, the resultant-based closure residual (1/V) sum res (x) x
# (radial and axial, / p), the radial stress transmitted to the grains by group (2) and the
# membrane radial stress (applied - transmitted, Eq. 6), with V the frame scalar membrane_volume.
import h5py, numpy as np, sys
f = h5py.File(sys.argv[1], 'r')
def lw(force, point):  # sum f (x) x
    return np.einsum('ki,kj->ij', force, point)
print("frame step stage eps_a  p_kPa  sig_rr5/p-1  resid_rr/p  resid_zz/p  transmitted_rr/p  membrane_rr_kPa  escaped  stretch_max")
h0 = None
for k in sorted(f['frames'].keys(), key=int):
    g = f['frames/' + k]
    if 'membrane' not in g: continue
    s = g['scalars'].attrs
    p = s['confining_pressure']
    if p <= 0: continue
    V = s['membrane_volume']
    pl = g['platens/z'][:]
    H = pl[1] - pl[0]
    stage = g.attrs['stage']
    if stage == 3 and h0 is None: h0 = H
    eps_a = 1 - H / h0 if h0 else 0.0
    G = g['groups']
    x_m = g['membrane/node_position'][:]
    s5 = -lw(G['fluid_membrane/force'][:], G['fluid_membrane/point'][:]) / V
    rr5 = 0.5 * (s5[0, 0] + s5[1, 1])
    res = lw(g['grains/resultant'][:], g['grains/position'][:]) + lw(g['membrane/resultant'][:], x_m)
    r = -res / V
    s2 = -lw(G['membrane_grain/force'][:], G['membrane_grain/point'][:]) / V
    tr = 0.5 * (s2[0, 0] + s2[1, 1])
    print(f"{k:>4} {g.attrs['step']:>7} {stage} {eps_a:6.4f} {p/1e3:6.2f} {rr5/p-1:10.2e} {0.5*(r[0,0]+r[1,1])/p:10.2e} {r[2,2]/p:10.2e} {tr/p:8.4f} {(rr5-tr)/1e3:8.3f} {s.get('escaped_grains', float('nan')):.0f} {s.get('bond_stretch_max', float('nan')):.3f}")
