# Settle a bed of NC rigid dumbbells in Yade 2023.02a and dump it (tools/clump_yade/README.md).
# Adapted from ../shared/anchors/yade/clump_throughput.py (same lattice, material, contact law, walls, dt):
# NC dumbbells (two touching spheres r = R) in an L x L box of 5 utils.wall planes, settled with local
# damping DAMP until the kinetic energy is below KE_STOP J (or SETTLE_MAX steps / SETTLE_CPU CPU-s),
# then UNDAMPED steps without damping; then the bed is written to DUMP:
#   one line per clump: cid  cx cy cz  qw qx qy qz  (x1 y1 z1 r1)  (x2 y2 z2 r2)
# (centre of mass, Yade's orientation quaternion, the two member spheres' centres and radii; repr floats).
# Environment: NC (2000), R, L, DT (4.3e-5; 0 -> 0.2*PWaveTimeStep), DAMP, KE_STOP, SETTLE_CPU, SETTLE_MAX,
# UNDAMPED, SEED, DUMP (bed.txt).   Run: nice -n 5 yade -n -x -j1 settle_dump.py
import os, time, math, random
from yade import utils
NC = int(os.environ.get('NC', '2000')); R = float(os.environ.get('R', '0.004')); L = float(os.environ.get('L', '0.2'))
E = float(os.environ.get('YOUNG', '1e7')); nu = float(os.environ.get('POISSON', '0.3')); cor = float(os.environ.get('COR', '0.5'))
mu = float(os.environ.get('MU', '0.5')); damp = float(os.environ.get('DAMP', '0.4'))
ke_stop = float(os.environ.get('KE_STOP', '1e-6'))
settle_cpu = float(os.environ.get('SETTLE_CPU', '400')); settle_max = int(os.environ.get('SETTLE_MAX', '40000'))
undamped = int(os.environ.get('UNDAMPED', '200')); random.seed(int(os.environ.get('SEED', '1')))
dump = os.environ.get('DUMP', 'bed.txt')
mat = O.materials.append(FrictMat(young=E, poisson=nu, density=2500, frictionAngle=math.atan(mu)))
for pos, ax, sense in [(0, 2, 1), (0, 0, 1), (L, 0, -1), (0, 1, 1), (L, 1, -1)]:
    O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=mat))
gap = 0.6*R; a_len, a_w = 4*R + gap, 2*R + gap
cl = []
k = 0; z = R + gap
while len(cl) < NC:
    alongx = (k % 2 == 0)
    nx, ny = (int((L - gap)//a_len), int((L - gap)//a_w)) if alongx else (int((L - gap)//a_w), int((L - gap)//a_len))
    dx, dy = (a_len, a_w) if alongx else (a_w, a_len)
    for i in range(nx):
        for j in range(ny):
            if len(cl) >= NC: break
            c = Vector3(gap/2 + (i + 0.5)*dx + random.uniform(-0.2, 0.2)*gap, gap/2 + (j + 0.5)*dy + random.uniform(-0.2, 0.2)*gap, z)
            e = Vector3(R, 0, 0) if alongx else Vector3(0, R, 0)
            cid, mids = O.bodies.appendClumped([utils.sphere(c + e, R, material=mat), utils.sphere(c - e, R, material=mat)])
            O.bodies[cid].state.vel = Vector3(random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.0))
            cl.append(cid)
    k += 1; z += a_w
print('clumps', len(cl), 'member spheres', 2*len(cl), 'layers', k, 'top z', z)
newton = NewtonIntegrator(damping=damp, gravity=(0, 0, -9.81))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=MatchMaker(algo='val', val=cor), es=MatchMaker(algo='val', val=cor))],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    newton,
]
dt_pw = utils.PWaveTimeStep()
O.dt = float(os.environ.get('DT', '4.3e-5')) or 0.2*dt_pw
def ke():
    s = 0.0
    for cid in cl:
        b = O.bodies[cid].state
        w = b.ori.conjugate()*b.angVel
        s += 0.5*b.mass*b.vel.squaredNorm() + 0.5*(b.inertia[0]*w[0]**2 + b.inertia[1]*w[1]**2 + b.inertia[2]*w[2]**2)
    return s
c0 = time.process_time()
while O.iter < settle_max and time.process_time() - c0 < settle_cpu:
    O.run(500, True)
    k_ = ke()
    print('settle iter %d t=%.3f KE=%.3g contacts=%d cpu=%.0f' % (O.iter, O.time, k_, O.interactions.countReal(), time.process_time() - c0), flush=True)
    if O.time > 0.2 and k_ < ke_stop: break
newton.damping = 0.0
O.run(undamped, True)
with open(dump, 'w') as f:
    f.write('# Yade 2023.02a settled dumbbell bed: NC=%d R=%r L=%r E=%r nu=%r rho=2500 e=%r mu=%r dt=%r iter=%d t=%r KE=%r contacts=%d\n'
            % (len(cl), R, L, E, nu, cor, mu, O.dt, O.iter, O.time, ke(), O.interactions.countReal()))
    f.write('# cid cx cy cz qw qx qy qz x1 y1 z1 r1 x2 y2 z2 r2\n')
    for cid in cl:
        s = O.bodies[cid].state
        ms = sorted(O.bodies[cid].shape.members.keys())
        q = s.ori
        vals = [s.pos[0], s.pos[1], s.pos[2], q[3], q[0], q[1], q[2]]   # Yade Quaternion indexing: (x, y, z, w)
        for m in ms:
            b = O.bodies[m]
            vals += [b.state.pos[0], b.state.pos[1], b.state.pos[2], b.shape.radius]
        f.write('%d ' % cid + ' '.join(repr(float(v)) for v in vals) + '\n')
zmax = max(b.state.pos[2] + b.shape.radius for b in O.bodies if isinstance(b.shape, Sphere))
print('RESULT settle_dump clumps=%d dt=%g (PWave*0.2=%.3g) iter=%d t=%.4f KE=%.3g contacts=%d zmax=%.4f cpu_s=%.0f dump=%s'
      % (len(cl), O.dt, 0.2*dt_pw, O.iter, O.time, ke(), O.interactions.countReal(), zmax, time.process_time() - c0, dump))
