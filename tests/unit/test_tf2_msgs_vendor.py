"""The vendored tf2_msgs (msgs/vendor/tf2_msgs, built where the PyPI wheels have none) is
upstream's TFMessage, byte for byte, so its type and type hash are the ones RViz2 and
`ros2 topic echo` expect from a system ROS."""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VENDOR = ROOT / 'msgs' / 'vendor' / 'tf2_msgs'

# ros2/geometry2, branch jazzy (commit 646342c6164e837d69460e3d28e7a025396544f6, tf2_msgs
# 0.36.4), file tf2_msgs/msg/TFMessage.msg, git blob fda1e4d0985406667d26b7b36cbbedc9bb497074
# (last changed upstream by 5744b191 "Moving tfMessage to TFMessage to adhere to naming
# conventions"). Its whole text:
UPSTREAM_TEXT = 'geometry_msgs/TransformStamped[] transforms\n'
UPSTREAM_BLOB = 'fda1e4d0985406667d26b7b36cbbedc9bb497074'


def git_blob_sha(data: bytes) -> str:
    """Git's object id of a file with these bytes (what `git hash-object` prints)."""
    return hashlib.sha1(b'blob %d\0' % len(data) + data).hexdigest()


def test_the_vendored_definition_is_the_upstream_text() -> None:
    data = (VENDOR / 'msg' / 'TFMessage.msg').read_bytes()
    assert data.decode() == UPSTREAM_TEXT
    assert git_blob_sha(data) == UPSTREAM_BLOB
    # The check can fail: one extra space gives another object id.
    assert git_blob_sha(data + b' ') != UPSTREAM_BLOB


def test_the_package_is_tf2_msgs_with_that_message_only() -> None:
    manifest = (VENDOR / 'package.xml').read_text()
    assert re.search(r'<name>tf2_msgs</name>', manifest)
    assert '<depend>geometry_msgs</depend>' in manifest
    cmake = (VENDOR / 'CMakeLists.txt').read_text()
    assert re.findall(r'"(msg/\w+\.msg)"', cmake) == ['msg/TFMessage.msg']
    assert (VENDOR / 'README.md').is_file()
    # colcon finds it through the workspace link (msgs/ itself is swarm_msgs, whose
    # subfolders colcon does not search).
    link = ROOT / 'ros2_ws' / 'src' / 'tf2_msgs'
    assert link.is_symlink() and link.resolve() == VENDOR.resolve()
    assert os.readlink(link) == '../../msgs/vendor/tf2_msgs'          # relative: any clone


def test_the_importable_tf_message_has_upstreams_layout() -> None:
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    assert TFMessage.get_fields_and_field_types() == {
        'transforms': 'sequence<geometry_msgs/TransformStamped>'}
    msg = TFMessage(transforms=[TransformStamped(child_frame_id='robot_0/base_link')])
    assert msg.transforms[0].child_frame_id == 'robot_0/base_link'
