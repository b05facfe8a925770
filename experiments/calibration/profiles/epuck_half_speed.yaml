# Calibration profile (experiments/calibration/pugh2009.yaml):
# the packaged e-puck at half its top speed (6.4 cm/s);
# everything else as swarm_pso_node/profiles/epuck.yaml.
name: epuck_half_speed
description: GCtronic e-puck, 8 IR (Pugh & Martinoli 2009)
radius: 0.035
height: 0.045
wheel_base: 0.053
max_speed: 0.064
mass: 0.15
ir_bearings_deg: [-17.2, -45.9, -90.0, -151.5, 151.5, 90.0, 45.9, 17.2]
ir_range: 0.05
ir_noise: 0.03
wheel_slip: 0.10
ir_rays_per_sensor: 3
ir_aperture_deg: 20.0
# Motor dynamics: the wheel speed follows commands at most this fast (m/s^2); the
# learner rate-limits its commands accordingly (-max to +max in 0.51 s).
max_acceleration: 0.5
