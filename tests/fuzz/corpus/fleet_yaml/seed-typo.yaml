vehicles:
  - id: sc-a
    model: A
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limts: {shoulder: 0.5, elbow: 0.5}
    intial_state: [0, 0, 0, 1]
