# One grain4 clump (Rb 8 mm, gravel on a steel wall, as heap.py) dropped vertex-down at 1 m/s without gravity:
# the restitution Yade's MindlinPhys en = 0.3 gives a clump, with the dashpot on the member sphere's own mass
# (Yade's default) and with the member masses set to the clump's (MEMBER_MASS=clump). A member straight
# below the centre of mass: the contact point's effective mass is the clump's mass M.
# Run: nice -n 5 yade -n -x -j1 drop_grain4.py
import os, math
from yade import utils
TEMPLATE = [((0.26, 0.26, 0.26), 0.55), ((-0.26, -0.26, 0.26), 0.55), ((-0.26, 0.26, -0.26), 0.55), ((0.26, -0.26, -0.26), 0.55)]
RB_T = 1.0003332099679083; rb = 0.008; s = rb/RB_T
gravel = O.materials.append(FrictMat(young=1e7, poisson=0.25, density=2650, frictionAngle=math.atan(0.6)))
steel = O.materials.append(FrictMat(young=2e11, poisson=0.3, density=7800, frictionAngle=math.atan(0.6)))
O.bodies.append(utils.wall(0, axis=2, sense=1, material=steel))
# rotate so that member 0 (direction (1,1,1)) points down (-z)
u = Vector3(1, 1, 1).normalized(); q = Quaternion(); q.setFromTwoVectors(u, Vector3(0, 0, -1))
h = 0.26*math.sqrt(3)*s + 0.55*s + 1e-4
c = Vector3(0, 0, h)
cid, mids = O.bodies.appendClumped([utils.sphere(c + q*(Vector3(*m)*s), r*s, material=gravel) for m, r in TEMPLATE], discretization=20)
O.bodies[cid].state.vel = Vector3(0, 0, -1.0)
if os.environ.get('MEMBER_MASS', '') == 'clump':
    for i in mids: O.bodies[i].state.mass = O.bodies[cid].state.mass
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=MatchMaker(algo='val', val=0.3), es=MatchMaker(algo='val', val=0.3))],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
O.dt = 0.3*0.55*0.0064/RB_T/math.sqrt(1e7/2650)
O.run(int(0.01/O.dt), True)
st = O.bodies[cid].state
print('RESULT drop_grain4 member_mass=%s clump_mass=%.4g member_mass_value=%.4g vz_out=%.5f e=%.4f angvel=%s'
      % (os.environ.get('MEMBER_MASS', 'own'), st.mass, O.bodies[mids[0]].state.mass, st.vel[2], st.vel[2]/1.0, st.angVel))
