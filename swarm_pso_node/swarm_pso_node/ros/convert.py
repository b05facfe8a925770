"""Conversions between swarm_msgs messages and the library's plain data."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from swarm_msgs.msg import Candidate, PersonalBests

from ..learning.protocol import CandidateId, CandidateReport, ShareMessage
from ..learning.stats import RunningStats


def stamp_to_s(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_stamp(t: float) -> Time:
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def share_to_msg(share: ShareMessage, stamp: Time) -> PersonalBests:
    msg = PersonalBests()
    msg.header.stamp = stamp
    msg.robot = share.sender
    msg.robot_index = share.sender_index
    msg.epoch = share.epoch
    msg.iteration = share.iteration
    msg.round = share.round
    msg.final = share.final
    cands = []
    for rep in share.reports:
        c = Candidate()
        c.particle = rep.id.particle
        c.born = rep.id.born
        c.is_pbest = rep.is_pbest
        c.position = np.asarray(rep.position, dtype=float)
        c.count = rep.stats.n
        c.mean = float(rep.stats.mean)
        c.m2 = float(rep.stats.m2)
        cands.append(c)
    msg.candidates = cands
    return msg


def msg_to_share(msg: PersonalBests) -> ShareMessage:
    reports = [CandidateReport(id=CandidateId(int(c.particle), int(c.born)),
                               position=np.asarray(c.position, dtype=float),
                               stats=RunningStats(int(c.count), float(c.mean), float(c.m2)),
                               is_pbest=bool(c.is_pbest))
               for c in msg.candidates]
    return ShareMessage(sender=msg.robot, sender_index=int(msg.robot_index), epoch=int(msg.epoch),
                        iteration=int(msg.iteration), round=int(msg.round), final=bool(msg.final),
                        reports=reports)
