# The angular heap pour of Sypka's scenarios/angle_of_repose_angular.ron in Yade 2023.02a
# (tools/clump_yade/README.md). 3 kg of tetrahedral four-sphere clumps ("grain4": members at
# (+-0.26, +-0.26, +-0.26) r 0.55, scaled so that the bounding radius about the union's centre of
# mass, 0.26*sqrt(3) + 0.55 = 1.000333, equals the drawn radius 6.4 / 8 / 9.6 mm, equal mass fractions)
# poured at 1 kg/s from a 50 mm box centred 0.13 m up, at -1 m/s, onto a steel floor (utils.wall),
# gravel rho 2650 E 1e7 nu 0.25, steel rho 7800 E 2e11 nu 0.3; Hertz-Mindlin (MindlinPhys, en = es = 0.3),
# friction 0.6 for both pairs (Yade takes the smaller frictionAngle), no rolling resistance, no local
# (Cundall) damping. Insertion: every INS_DT s, grains are drawn (number weights 1/Rb^3: equal mass
# fractions) and placed at uniform random centres in the box shrunk by their bounding radius, never
# overlapping an earlier grain's bounding sphere (40 tries each, as Sypka's factory), with a uniformly
# random orientation (Shoemake), until the inserted mass reaches RATE * t (mass counted as Sypka does:
# rho * V_union * Rb^3, V_union = 2.271142555 Rb^3 from grain4.py); 3 kg in all. Clump mass and inertia
# from Yade's grid integration of the union (appendClumped discretization DISC). Grains leaving
# |x|, |y| > 0.5 m or z < -0.05 m are erased (Sypka's domain). At the end (and at DUMP_TIMES) the member
# spheres are written as a LIGGGHTS-style dump `ITEM: ATOMS id radius x y z` for tools/analyze_heap.py.
# Yade's Law2_ScGeom_MindlinPhys_Mindlin sizes the dashpots with the member spheres' own masses (0.307 M for
# grain4: a clump landing vertex-down on the floor then leaves at e = 0.476, drop_grain4.py); MEMBER_MASS=clump
# sets every member's mass to its clump's M (only the dashpots read it; Yade moves members with the clump),
# which gives 0.297 there; Sypka's dashpots read the clump's effective mass at the contact point (0.59-1 M).
# Environment: MEMBER_MASS (own | clump), DURATION (4.5), DTFRAC (0.3 x PWaveTimeStep of the smallest member sphere), DISC (20),
#   INS_DT (0.002), RATE (1.0), TOTAL (3.0), SEED (11), OUT (heap), DUMP_TIMES ("3.5,4.0").
# Run: nice -n 5 yade -n -x -j1 heap.py
import os, time, math, random
from yade import utils
dur = float(os.environ.get('DURATION', '4.5')); dtfrac = float(os.environ.get('DTFRAC', '0.3'))
disc = int(os.environ.get('DISC', '20')); ins_dt = float(os.environ.get('INS_DT', '0.002'))
rate = float(os.environ.get('RATE', '1.0')); total = float(os.environ.get('TOTAL', '3.0'))
member_mass = os.environ.get('MEMBER_MASS', 'own')
out = os.environ.get('OUT', 'heap'); random.seed(int(os.environ.get('SEED', '11')))
dump_times = [float(x) for x in os.environ.get('DUMP_TIMES', '3.5,4.0').split(',') if x]
RHO, E, NU, MU, COR = 2650.0, 1e7, 0.25, 0.6, 0.3
TEMPLATE = [((0.26, 0.26, 0.26), 0.55), ((-0.26, -0.26, 0.26), 0.55), ((-0.26, 0.26, -0.26), 0.55), ((0.26, -0.26, -0.26), 0.55)]
RB_T = max(math.sqrt(sum(x*x for x in c)) + r for c, r in TEMPLATE)   # COM at the origin by symmetry: 1.000333
V_UNION = 2.271142555331999                                            # union volume / Rb^3 (grain4.py)
RADII = [0.0064, 0.008, 0.0096]; W = [1.0/r**3 for r in RADII]          # equal mass fractions -> number weights
BOX_C, BOX_H = Vector3(0, 0, 0.13), 0.025
gravel = O.materials.append(FrictMat(young=E, poisson=NU, density=RHO, frictionAngle=math.atan(MU), label='gravel'))
steel = O.materials.append(FrictMat(young=2e11, poisson=0.3, density=7800, frictionAngle=math.atan(MU), label='steel'))
O.bodies.append(utils.wall(0, axis=2, sense=1, material=steel))
rmin = 0.55*min(RADII)/RB_T
dt_pw = rmin/math.sqrt(E/RHO)            # utils.PWaveTimeStep() of the smallest member sphere (none exist yet)
O.dt = dtfrac*dt_pw
grains = []   # (clump id, Rb)
state = {'mass': 0.0, 'yade_mass': 0.0, 'n': 0, 'fails': 0, 'next_dump': 0}

def rand_quat():
    u1, u2, u3 = random.random(), random.random(), random.random()
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    return Quaternion(b*math.cos(2*math.pi*u3), a*math.sin(2*math.pi*u2), a*math.cos(2*math.pi*u2), b*math.sin(2*math.pi*u3))  # (w, x, y, z)

def insert():
    target = min(total, rate*O.time)
    near = [(O.bodies[cid].state.pos, rb) for cid, rb in grains if O.bodies[cid] and O.bodies[cid].state.pos[2] > BOX_C[2] - BOX_H - 0.02]
    while state['mass'] < target - 1e-12:
        rb = state.get('pending') or random.choices(RADII, weights=W)[0]   # a grain that did not fit is tried again
        placed = None
        for _ in range(40):
            h = BOX_H - rb
            c = BOX_C + Vector3(random.uniform(-h, h), random.uniform(-h, h), random.uniform(-h, h))
            if all((c - p).norm() >= rb + r2 for p, r2 in near):
                placed = c; break
        if placed is None:
            state['fails'] += 1; state['pending'] = rb; return   # region too crowded: wait for the next insertion
        state['pending'] = None
        q = rand_quat(); s = rb/RB_T
        sph = [utils.sphere(placed + q*(Vector3(*m)*s), r*s, material=gravel) for m, r in TEMPLATE]
        cid, mids = O.bodies.appendClumped(sph, discretization=disc)
        O.bodies[cid].state.vel = Vector3(0, 0, -1.0)
        if member_mass == 'clump':      # the dashpots read the member's mass: give them the clump's (see the header)
            for i in mids: O.bodies[i].state.mass = O.bodies[cid].state.mass
        grains.append((cid, rb)); near.append((placed, rb))
        state['mass'] += RHO*V_UNION*rb**3; state['yade_mass'] += O.bodies[cid].state.mass; state['n'] += 1

def cull():
    for cid, rb in list(grains):
        p = O.bodies[cid].state.pos
        if abs(p[0]) > 0.5 or abs(p[1]) > 0.5 or p[2] < -0.05:
            O.bodies.erase(cid, True); grains.remove((cid, rb)); state['culled'] = state.get('culled', 0) + 1

def ke():
    s = 0.0
    for cid, rb in grains:
        b = O.bodies[cid].state
        w = b.ori.conjugate()*b.angVel
        s += 0.5*b.mass*b.vel.squaredNorm() + 0.5*(b.inertia[0]*w[0]**2 + b.inertia[1]*w[1]**2 + b.inertia[2]*w[2]**2)
    return s

def write_dump(path):
    sp = [b for b in O.bodies if b and isinstance(b.shape, Sphere)]
    with open(path, 'w') as f:
        f.write('ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n-0.5 0.5\n-0.5 0.5\n-0.05 0.5\nITEM: ATOMS id radius x y z\n' % (O.iter, len(sp)))
        for b in sp:
            f.write('%d %r %r %r %r\n' % (b.id, b.shape.radius, b.state.pos[0], b.state.pos[1], b.state.pos[2]))
    print('DUMP %s t=%.4f spheres=%d' % (path, O.time, len(sp)), flush=True)

c0 = time.process_time(); w0 = time.time()
def report():
    print('t=%.3f iter=%d grains=%d inserted=%.4f kg (yade clump masses %.4f kg) behind=%.4f kg KE=%.4g J contacts=%d cpu=%.0f s fails=%d' %
          (O.time, O.iter, len(grains), state['mass'], state['yade_mass'], min(total, rate*O.time) - state['mass'], ke(), O.interactions.countReal(), time.process_time() - c0, state['fails']), flush=True)
    k = state['next_dump']
    if k < len(dump_times) and O.time >= dump_times[k] - 1e-9:
        write_dump('%s_t%.2f.dump' % (out, dump_times[k])); state['next_dump'] = k + 1

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=0.5*rmin),   # Yade's default 0.5 r_min (no spheres at t = 0)
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=MatchMaker(algo='val', val=COR), es=MatchMaker(algo='val', val=COR))],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81)),
    PyRunner(command='insert()', virtPeriod=ins_dt, initRun=True),
    PyRunner(command='cull()', virtPeriod=0.05),
    PyRunner(command='report()', virtPeriod=0.1),
]
print('grain4 Rb_template=%.6f dt=%.4g (%.2f x PWave %.4g) steps=%d disc=%d' % (RB_T, O.dt, dtfrac, dt_pw, int(dur/O.dt), disc), flush=True)
O.run(int(math.ceil(dur/O.dt)), True)
report()
write_dump('%s.dump' % out)
m_final = sum(O.bodies[cid].state.mass for cid, rb in grains)
print('RESULT heap_yade grains=%d inserted_mass=%.4f kg (Sypka-style) yade_clump_mass_inserted=%.4f kg present_yade_mass=%.4f culled=%d t=%.4f steps=%d dt=%.4g KE_end=%.4g contacts=%d cpu_s=%.0f wall_s=%.0f fails=%d'
      % (state['n'], state['mass'], state['yade_mass'], m_final, state.get('culled', 0), O.time, O.iter, O.dt, ke(), O.interactions.countReal(), time.process_time() - c0, time.time() - w0, state['fails']))
