# Times Yade 2023.02a on a dumped dumbbell bed (settle_dump.py), the bed Sypka runs from bed_to_sypka.py.
# The bed is rebuilt at rest (zero velocities, no contact history, as in Sypka), no damping, gravity -z;
# WARM untimed steps (collider and contacts built), then NSTEPS steps timed with process_time (one thread).
# Environment: BED (bed.txt), NSTEPS (3000), WARM (20), DT (default: the dump's), TAG (label), CHECK (1: print
#   the largest member-centre difference from the dump after rebuilding).
# Run: nice -n 5 yade -n -x -j1 samebed_yade.py
import os, time, math
from yade import utils
bed = os.environ.get('BED', 'bed.txt'); nsteps = int(os.environ.get('NSTEPS', '3000')); warm = int(os.environ.get('WARM', '20'))
tag = os.environ.get('TAG', '')
hdr = [l for l in open(bed) if l.startswith('#')][0]
par = dict(kv.split('=') for kv in hdr.split()[5:] if '=' in kv)
L, E, nu, cor, mu = float(par['L']), float(par['E']), float(par['nu']), float(par['e']), float(par['mu'])
dt = float(os.environ.get('DT', par['dt']))
mat = O.materials.append(FrictMat(young=E, poisson=nu, density=2500, frictionAngle=math.atan(mu)))
for pos, ax, sense in [(0, 2, 1), (0, 0, 1), (L, 0, -1), (0, 1, 1), (L, 1, -1)]:
    O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=mat))
rows = [list(map(float, l.split())) for l in open(bed) if not l.startswith('#')]
cl, mem = [], []
for r in rows:
    m1, m2 = r[8:12], r[12:16]
    cid, mids = O.bodies.appendClumped([utils.sphere(Vector3(*m1[:3]), m1[3], material=mat), utils.sphere(Vector3(*m2[:3]), m2[3], material=mat)])
    cl.append(cid); mem.append((mids, m1, m2))
newton = NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=MatchMaker(algo='val', val=cor), es=MatchMaker(algo='val', val=cor))],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    newton,
]
O.dt = dt
if os.environ.get('CHECK', '1') == '1':
    dmax = max(max((O.bodies[mids[0]].state.pos - Vector3(*m1[:3])).norm(), (O.bodies[mids[1]].state.pos - Vector3(*m2[:3])).norm())
               for mids, m1, m2 in mem)
    print('CHECK rebuilt member centres vs dump: max |d| = %.3g m' % dmax)
def counts():
    ss = sw = 0
    for i in O.interactions:
        if not i.isReal: continue
        if isinstance(O.bodies[i.id1].shape, Wall) or isinstance(O.bodies[i.id2].shape, Wall): sw += 1
        else: ss += 1
    return ss, sw
def ke():
    s = 0.0
    for cid in cl:
        b = O.bodies[cid].state
        w = b.ori.conjugate()*b.angVel
        s += 0.5*b.mass*b.vel.squaredNorm() + 0.5*(b.inertia[0]*w[0]**2 + b.inertia[1]*w[1]**2 + b.inertia[2]*w[2]**2)
    return s
O.run(warm, True)
ss0, sw0 = counts()
t0 = time.time(); c0 = time.process_time()
O.run(nsteps, True)
wall = time.time() - t0; cpu = time.process_time() - c0
ss, sw = counts()
print('RESULT samebed_yade tag=%s date=%s clumps=%d dt=%r warm=%d steps=%d cpu_s=%.3f wall_s=%.3f clump_steps_per_cpu_s=%.5g '
      'contacts_after_warm=%d (sphere-sphere %d, wall %d) contacts_end=%d (sphere-sphere %d, wall %d) KE_end=%.3g load=%s'
      % (tag, time.strftime('%Y-%m-%dT%H:%M:%S'), len(cl), O.dt, warm, nsteps, cpu, wall, len(cl)*nsteps/cpu,
         ss0 + sw0, ss0, sw0, ss + sw, ss, sw, ke(), ' '.join(open('/proc/loadavg').read().split()[0:3])))
