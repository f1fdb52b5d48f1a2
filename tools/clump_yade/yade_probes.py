# Two facts about Yade 2023.02a that the comparisons depend on (tools/clump_yade/README.md):
# 1. a clump member keeps its own sphere mass and is "dynamic" (so Law2_ScGeom_MindlinPhys_Mindlin's dashpot,
#    which reads the two bodies' state.mass, uses the member sphere's mass, not the clump's);
# 2. Ig2_Wall_Sphere_ScGeom sets refR1 = refR2 = R, so the Hertz constant kno of a wall contact is the one of
#    R* = R/2 (1/sqrt(2) of the sphere-plane Hertz stiffness with R* = R that Sypka uses).
# Also prints NewtonIntegrator.exactAsphericalRot (the clump rotation integrator in use).
# Run: yade -n -x -j1 yade_probes.py
import math
from yade import utils
m = O.materials.append(FrictMat(young=1e7, poisson=0.25, density=2650))
w = O.bodies.append(utils.wall(0, axis=2, sense=1, material=m))
cid, mids = O.bodies.appendClumped([utils.sphere((0.1, 0, 0.01), 0.004, material=m), utils.sphere((0.105, 0, 0.01), 0.004, material=m)], discretization=20)
print("PROBE wall dynamic", O.bodies[w].dynamic, "mass", O.bodies[w].state.mass)
for i in mids: print("PROBE member", i, "dynamic", O.bodies[i].dynamic, "mass", O.bodies[i].state.mass, "(sphere: %.6g)" % (2650*4/3*math.pi*0.004**3))
print("PROBE clump mass", O.bodies[cid].state.mass)
O.bodies.append(utils.sphere((0, 0, 0.0039), 0.004, material=m))
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(en=MatchMaker(algo='val', val=0.3), es=MatchMaker(algo='val', val=0.3))],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0), label='newton')]
O.dt = 1e-7; O.step()
i = [i for i in O.interactions.all() if i.isReal][0]
Es = 1e7/(2*(1 - 0.25**2))
print("PROBE wall contact refR1", i.geom.refR1, "refR2", i.geom.refR2, "kno", i.phys.kno, "; Hertz kno with R*=R:", 4/3*Es*math.sqrt(0.004), "with R*=R/2:", 4/3*Es*math.sqrt(0.002))
print("PROBE exactAsphericalRot", newton.exactAsphericalRot)
