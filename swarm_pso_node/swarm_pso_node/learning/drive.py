"""Differential-drive conversions between normalised wheel speeds and a twist.

Learners command wheels in [-1, 1] (fraction of the profile's max speed); on the wire
the command is a geometry_msgs/Twist (linear.x in m/s, angular.z in rad/s). Both
bridges and the in-process runner use these two functions so that the round trip is
the same everywhere.
"""
from __future__ import annotations

import math


def wheels_to_twist(left: float, right: float, max_speed: float,
                    wheel_base: float) -> tuple[float, float]:
    """Normalised wheel speeds -> (linear m/s, angular rad/s)."""
    vl, vr = left * max_speed, right * max_speed
    return (vl + vr) / 2.0, (vr - vl) / wheel_base


def twist_to_wheels(linear: float, angular: float, max_speed: float,
                    wheel_base: float) -> tuple[float, float]:
    """(linear m/s, angular rad/s) -> normalised wheel speeds, clipped to [-1, 1]."""
    half = angular * wheel_base / 2.0
    left = (linear - half) / max_speed
    right = (linear + half) / max_speed
    return min(1.0, max(-1.0, left)), min(1.0, max(-1.0, right))


RANGE_SLACK = 1e-6     # rounding of the twist round trip; anything beyond is not a learner's


def command_valid(linear: float, angular: float, max_speed: float, wheel_base: float) -> bool:
    """True for a finite twist whose wheel speeds are within full speed: what a learner
    sends. Bridges reject (and count) anything else instead of clipping it, so an outside
    +-1e308 never turns into a full-speed command."""
    if not (math.isfinite(linear) and math.isfinite(angular)):
        return False
    half = angular * wheel_base / 2.0
    limit = max_speed * (1.0 + RANGE_SLACK)
    return abs(linear - half) <= limit and abs(linear + half) <= limit
