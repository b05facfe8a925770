"""The operator's side of the bridge's control services: signed requests
(swarm_pso_node/control.py) for ``/bridge/pause`` and ``/bridge/reset``. Used by the
recorder (``bag record --start-swarm``), ``scripts/ros2 bridge`` and the tests."""
from __future__ import annotations

from typing import Any, Optional

import numpy as np
from swarm_msgs.srv import Pause, Reset

from swarm_pso_node import control
from swarm_pso_node.ros import qos


def pause_request(signer: Optional[control.Signer], data: bool) -> Pause.Request:
    """A pause (True) or resume (False) request, signed when ``signer`` is given."""
    req = Pause.Request(data=bool(data))
    if signer is not None:
        req.seq, auth = signer.sign(qos.BRIDGE_PAUSE, control.pause_fields(data))
        req.auth = np.frombuffer(auth, dtype=np.uint8)
    return req


def reset_request(signer: Optional[control.Signer]) -> Reset.Request:
    req = Reset.Request()
    if signer is not None:
        req.seq, auth = signer.sign(qos.BRIDGE_RESET, control.reset_fields())
        req.auth = np.frombuffer(auth, dtype=np.uint8)
    return req


class ControlClients:
    """Clients of both services on ``node``; requests signed with the operator key
    (None: unsigned, which only a bridge with ``auth`` off and no operator key serves)."""

    def __init__(self, node: Any, key: Optional[bytes]) -> None:
        self.signer = control.Signer(key) if key is not None else None
        self.pause = node.create_client(Pause, qos.BRIDGE_PAUSE)
        self.reset = node.create_client(Reset, qos.BRIDGE_RESET)

    def pause_request(self, data: bool) -> Pause.Request:
        # Signed just before it is sent: a seq drawn long before would lose to a later one.
        return pause_request(self.signer, data)

    def reset_request(self) -> Reset.Request:
        return reset_request(self.signer)

    def destroy(self, node: Any) -> None:
        node.destroy_client(self.pause)
        node.destroy_client(self.reset)
