vehicles:
  - id: si
    model: D
    links: {m1: 0.75, L1: 1.0, r1: 0.5, Ic1: 0.0625, m2: 0.75, r: 0.5, Ic2: 0.0625}
    torque_limits: {shoulder: 2.0, elbow: 0.5}
    initial_state: [0.1, 0.2, -0.3, 0.4]
  - id: sb
    model: B
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
    initial_state: [0, 0, 1, 0.5]
