# The fleet: every vehicle the planner, executor and plant simulator know.
# One vehicle of each model of the paper, with its nondimensional constants
# (two identical uniform links, I1 = I2 = 0.25, I3 = 1, I4 = 0.375, unit torque limits):
# time is then in the paper's nondimensional unit.
#
#   id:               DDS key of every message about this vehicle
#   model:            A (elbow locked), B (shoulder locked), C (joint torques), D (direct torque on link 2)
#   mass_properties:  I1..I4 of the paper (I3 = I1 + m2 L1^2, I4 = m2 r L1), inertia unit
#                     or links: {m1, L1, r1, Ic1, m2, r, Ic2} in SI units
#   torque_limits:    shoulder and elbow (or link-2) limits, torque unit, > 0
#   initial_state:    [theta1, theta1', theta2, theta2'] at simulation start, rad and rad/time
vehicles:
  - id: sc-a
    model: A
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
    initial_state: [0, 0, 0, 0]
  - id: sc-b
    model: B
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
    initial_state: [0, 0, 0, 0]
  - id: sc-c
    model: C
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
    initial_state: [0, 0, 0, 0]
  - id: sc-d
    model: D
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
    initial_state: [0, 0, 0, 0]
