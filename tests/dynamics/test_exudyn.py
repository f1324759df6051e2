"""Independent simulator: Exudyn's geometrically exact 2D beams (ObjectBeamGeometricallyExact2D,
with axial, shear and bending stiffness and cross-section rotary inertia) on the
paper-table3 arm with prescribed joint angles, compared with flexarm's large model
(kinematics = "complete", rotary_inertia = true).

The Exudyn model: per link n_e two-node Beam2D elements on NodeRigidBody2D nodes;
joint 1 fixes the root node's position and prescribes its rotation; joint 2 ties
link 2's root node to link 1's tip node (positions equal, rotation difference
prescribed: the motor sits on link 1's tip section). Gravity -Y (= -Z of flexarm).
The payload is a point mass (NodePoint2D + MassPoint2D tied to the tip node). Static
equilibrium (SolveStatic, joint offsets frozen) is the initial state; generalized-
alpha with spectral radius 0.9, the same step as flexarm. Joint torques are the
Lagrange multipliers of the rotation constraints.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.config import load_preset
from flexarm.models import Trajectory, get_model
from flexarm.profiles import Trapezoid

DESIGN = np.array([0.25, 0.75, 0.25, 0.75])


def scenario(G, tip=0.0):
    sc = load_preset("paper-table3", overrides=[("links.shear_modulus", G)])
    return replace(sc, arm=sc.arm.with_payload(tip))


def motion(sc, n=401):
    arm, task = sc.arm, sc.task
    q0 = kinematics.inverse(arm.lengths, np.array(task.start), task.elbow)
    q1 = kinematics.inverse(arm.lengths, np.array(task.goal), task.elbow)
    return Trajectory.from_profile(Trapezoid(2), DESIGN, q0, q1, task.duration, n)


def exudyn_prescribed(arm, traj, elements=4, dt=1e-3, rho_inf=0.9, beta=0.0):
    """Run the Exudyn model; returns (t, tau (N, 2), tip (N, 2), wall time s).

    ``beta`` (s): material damping proportional to each stiffness (bending, axial, shear
    damping = beta times the stiffness), flexarm's stiffness-proportional damping beta K."""
    import exudyn as exu
    from exudyn.itemInterface import (
        LoadMassProportional,
        MarkerBodyMass,
        MarkerNodeCoordinate,
        MassPoint2D,
        NodePoint2D,
        NodePointGround,
        NodeRigidBody2D,
        ObjectBeamGeometricallyExact2D,
        ObjectConnectorCoordinate,
        SensorNode,
        SensorObject,
    )
    from scipy.interpolate import CubicHermiteSpline

    t0 = time.perf_counter()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = arm.gravity
    ground = mbs.AddNode(NodePointGround())
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    th0 = traj.q[0]
    splines = [CubicHermiteSpline(traj.t, traj.q[:, j], traj.dq[:, j]) for j in range(2)]
    frozen = [True]

    def offset(j):
        def f(mbs_, t, itemNumber, lOffset):
            if frozen[0]:
                return 0.0
            return float(splines[j](t)) - th0[j]
        return f

    r = np.zeros(2)
    phi = 0.0
    tips, roots, joint_c = [], [], []
    prev_tip = None
    for i, link in enumerate(arm.links):
        phi += th0[i]
        e = np.array([np.cos(phi), np.sin(phi)])
        h = link.length / elements
        nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[*(r + k * h * e), phi]))
                 for k in range(elements + 1)]
        for k in range(elements):
            b = mbs.AddObject(ObjectBeamGeometricallyExact2D(
                nodeNumbers=[nodes[k], nodes[k + 1]], length=h,
                massPerLength=link.density * link.area,
                crossSectionInertia=link.density * link.second_moment,
                bendingStiffness=link.youngs_modulus * link.second_moment,
                axialStiffness=link.youngs_modulus * link.area,
                shearStiffness=link.shear_factor * link.shear_modulus * link.area,
                bendingDamping=beta * link.youngs_modulus * link.second_moment,
                axialDamping=beta * link.youngs_modulus * link.area,
                shearDamping=beta * link.shear_factor * link.shear_modulus * link.area))
            mb = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
            mbs.AddLoad(LoadMassProportional(markerNumber=mb, loadVector=[0, -g, 0]))
        mk = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
              for c in range(3)]
        if prev_tip is None:
            for c in range(2):
                mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mg, mk[c]]))
            joint_c.append(mbs.AddObject(ObjectConnectorCoordinate(
                markerNumbers=[mg, mk[2]], offsetUserFunction=offset(i))))
        else:
            mp = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=prev_tip, coordinate=c))
                  for c in range(3)]
            for c in range(2):
                mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mp[c], mk[c]]))
            joint_c.append(mbs.AddObject(ObjectConnectorCoordinate(
                markerNumbers=[mp[2], mk[2]], offsetUserFunction=offset(i))))
        roots.append(nodes[0])
        tips.append(nodes[-1])
        prev_tip = nodes[-1]
        r = r + link.length * e
    tip_node = tips[-1]
    if arm.payload.mass > 0:  # a point mass tied to the tip node (no rotary inertia)
        assert arm.payload.inertia == 0.0
        pn = mbs.AddNode(NodePoint2D(referenceCoordinates=list(r)))
        pm = mbs.AddObject(MassPoint2D(nodeNumber=pn, physicsMass=arm.payload.mass))
        for c in range(2):
            ma = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=tip_node, coordinate=c))
            mbp = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=pn, coordinate=c))
            mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[ma, mbp]))
        mpl = mbs.AddMarker(MarkerBodyMass(bodyNumber=pm))
        mbs.AddLoad(LoadMassProportional(markerNumber=mpl, loadVector=[0, -g, 0]))
    s_tip = mbs.AddSensor(SensorNode(nodeNumber=tip_node, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Position))
    s_tau = [mbs.AddSensor(SensorObject(objectNumber=c, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Force))
             for c in joint_c]
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = traj.t[1] - traj.t[0]
    ss.timeIntegration.numberOfSteps = int(round(traj.t[-1] / dt))
    ss.timeIntegration.endTime = float(traj.t[-1])
    ss.timeIntegration.generalizedAlpha.spectralRadius = rho_inf
    ss.timeIntegration.newton.relativeTolerance = 1e-8
    ss.timeIntegration.newton.absoluteTolerance = 1e-10
    ss.timeIntegration.verboseMode = 0
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.newton.relativeTolerance = 1e-8
    ss.staticSolver.numberOfLoadSteps = 10
    ss.linearSolverType = exu.LinearSolverType.EXUdense
    exu.SolveStatic(mbs, ss, showHints=True)
    u = mbs.systemData.GetODE2Coordinates()
    mbs.systemData.SetODE2Coordinates(u, configuration=exu.ConfigurationType.Initial)
    frozen[0] = False
    exu.SolveDynamic(mbs, ss)
    wall = time.perf_counter() - t0
    d_tip = mbs.GetSensorStoredData(s_tip)
    d_tau = [mbs.GetSensorStoredData(s) for s in s_tau]
    t = d_tip[:, 0]
    tip = d_tip[:, 1:3]
    tau = np.stack([d[:, 1] for d in d_tau], axis=1)
    return t, tau, tip, wall


def compare(G, elements=4, dt=1e-3, tip_mass=0.0, axial="none"):
    """Torque RMS difference (% of peak) and max tip distance (m), Exudyn vs flexarm."""
    sc = scenario(G, tip_mass)
    traj = motion(sc)
    te, tau_e, tip_e, _ = exudyn_prescribed(sc.arm, traj, elements, dt)
    arm = replace(sc.arm, links=tuple(replace(lk, elements=elements) for lk in sc.arm.links))
    opts = replace(sc.model, kind="large", kinematics="complete", rotary_inertia=True,
                   time_step=dt, axial_strain=axial)
    r = get_model(opts).prescribed(arm, traj)
    tau_f = r.tau
    tau_e = np.stack([np.interp(traj.t, te, tau_e[:, j]) for j in range(2)], 1)
    tip_e = np.stack([np.interp(traj.t, te, tip_e[:, j]) for j in range(2)], 1)
    sign = np.sign((tau_e * tau_f).sum(0))          # multiplier sign convention
    tau_e = tau_e * sign
    peak = np.abs(tau_f).max(0)
    rms = np.sqrt(((tau_e - tau_f) ** 2).mean(0)) / peak * 100
    dist = np.hypot(*(tip_e - r.tip).T).max()
    return rms, dist, sign


@pytest.mark.parametrize(("G", "torque_pct", "tip_m"), [(1.6e10, 1.0, 1e-3), (1.6e6, 2.0, 3e-3)])
def test_against_exudyn(G, torque_pct, tip_m):
    pytest.importorskip("exudyn")
    rms, dist, sign = compare(G)
    assert np.all(rms <= torque_pct), rms
    assert dist <= tip_m, dist
