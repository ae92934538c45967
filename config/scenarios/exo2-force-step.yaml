# exo2, the seed's test case (a): from the operating posture q0, a patient force step
# Z_F = -1 N at t0 = 1 s; 3 s. Keys are rig-file keys; the profile path is relative to the rig file.
model.initial.gamma: 0.6
model.initial.delta: 0.7
plant.duration_s: 3.0
plant.scenario: scenarios/exo2-force-step.csv
