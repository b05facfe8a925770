# K-Team Khepera (I), the robot of Pugh & Martinoli (AAMAS 2006) in Webots.
#
# 55 mm diameter, 30 mm high, about 80 g, wheel base 53 mm (K-Team Khepera user manual).
# 8 IR proximity sensors, "six in front, two in back" (Pugh 2006, Sec. 3.1), in the
# robot's order: left, front-left 45, front-left, front-right, front-right 45, right,
# back-right, back-left. Directions from the user manual's sensor layout: 90, 45, 10,
# -10, -45, -90 degrees in front and the two rear sensors looking backwards (+-170 here,
# so they differ), robot frame, 0 = forward, counter-clockwise positive.
# Sensing as the paper states it: maximum range 5 cm, output linear from 0 at 5 cm to
# its maximum at contact (5.12 in the paper, here normalised to 1), 10 % noise, 10 %
# wheel slip, 128 ms control step. The paper gives no speed; max_speed 0.1 m/s and the
# acceleration were decided for this project. With the recurrent controller: 2 (8 + 3)
# = 22 weights (Pugh 2006: "22 weights total").
name: khepera
description: K-Team Khepera (I), 8 IR (Pugh & Martinoli 2006)
radius: 0.0275
height: 0.03
wheel_base: 0.053
max_speed: 0.1
mass: 0.08
ir_bearings_deg: [90.0, 45.0, 10.0, -10.0, -45.0, -90.0, -170.0, 170.0]
ir_range: 0.05
ir_noise: 0.10
wheel_slip: 0.10
ir_rays_per_sensor: 3
ir_aperture_deg: 20.0
max_acceleration: 0.4
