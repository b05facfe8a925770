"""scripts/topic against a publisher in another process: list, info, echo, hz, bad input."""

from __future__ import annotations

import re
import subprocess
import time
from typing import Any, Iterator

import pytest
import yaml

import helpers

TOPIC = '/tool_test/proximity'
TYPE = 'swarm_msgs/msg/Proximity'
RATE_HZ = 10.0


def run_tool(env: dict[str, str], *args: str,
             timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run scripts/topic (the real wrapper, env.sh included) and capture its output."""
    return subprocess.run([str(helpers.SCRIPTS_DIR / 'topic'), *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def tool_env(ros_env: dict[str, str]) -> Iterator[dict[str, str]]:
    """The session environment with a DDS domain of this test's own.

    In the session's domain, participants of earlier tests' processes can linger in the
    discovery caches for a while (their topics were listed, this test's was not yet).
    """
    domain_id, lock = helpers.allocate_domain_id()
    try:
        yield dict(ros_env, ROS_DOMAIN_ID=str(domain_id))
    finally:
        lock.close()


@pytest.fixture
def publisher(ros_process: Any, tool_env: dict[str, str]) -> helpers.RosProcess:
    proc = ros_process(helpers.python_argv(helpers.TESTS_DIR / 'publisher.py',
                                           '--pub', f'{TOPIC}={TYPE}',
                                           '--rate', str(RATE_HZ)), name='publisher',
                       env={'ROS_DOMAIN_ID': tool_env['ROS_DOMAIN_ID']})
    proc.wait_for_output('^ready$')
    return proc


def test_list_info_echo_hz(publisher: helpers.RosProcess, tool_env: dict[str, str]) -> None:
    ros_env = tool_env
    # Discovery takes what it takes on a loaded machine: list until the topic shows up.
    deadline = time.monotonic() + 90
    while True:
        listed = run_tool(ros_env, 'list', '-t', '--spin-time', '2')
        assert listed.returncode == 0, listed.stderr
        if f'{TOPIC} [{TYPE}]' in listed.stdout.splitlines() or time.monotonic() > deadline:
            break
    assert f'{TOPIC} [{TYPE}]' in listed.stdout.splitlines(), listed.stdout

    info = run_tool(ros_env, 'info', TOPIC, '-v')
    assert info.returncode == 0, info.stderr
    assert f'Type: {TYPE}' in info.stdout
    assert 'Publisher count: 1' in info.stdout
    assert 'Reliability: RELIABLE' in info.stdout

    echo = run_tool(ros_env, 'echo', TOPIC, '--once', '--timeout', '20', '--duration', '30')
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout.rstrip().endswith('---'), echo.stdout
    document = yaml.safe_load(echo.stdout.split('---')[0])
    expected = helpers.fill_message(helpers.import_message(TYPE), 1)
    assert document['robot'] == expected.robot
    assert document['values'] == list(expected.values)
    assert document['header']['stamp']['sec'] == expected.header.stamp.sec

    field = run_tool(ros_env, 'echo', TOPIC, '--count', '2', '--field', 'robot',
                     '--duration', '30')
    assert field.returncode == 0, field.stderr
    assert field.stdout.split() == [expected.robot, '---', expected.robot, '---']

    hz = run_tool(ros_env, 'hz', TOPIC, '--duration', '4', '--timeout', '20')
    assert hz.returncode == 0, hz.stderr
    rates = [float(r) for r in re.findall(r'average rate: ([0-9.]+)', hz.stdout)]
    assert rates, hz.stdout
    # Loose on purpose: a loaded 2-core machine delays callbacks; only the order matters.
    assert 0.5 * RATE_HZ <= rates[-1] <= 1.5 * RATE_HZ, hz.stdout


@pytest.mark.parametrize('args, message', [
    (('echo', 'bad//name'), 'invalid topic name'),
    (('echo', '/tool_test/absent', '--timeout', '1'), 'did not appear'),
    (('hz', '/tool_test/absent', '--timeout', '1'), 'did not appear'),
    (('info', '/tool_test/absent', '--timeout', '1', '--spin-time', '0'), 'did not appear'),
    (('echo', '/x', 'not_a_type'), 'invalid message type'),
    (('echo', '/x', 'no_such_pkg/msg/Thing'), 'cannot import'),
    (('echo', '/x', '--count', 'zero'), 'not an integer'),
])
def test_bad_input_is_a_clear_error(ros_env: dict[str, str], args: tuple[str, ...],
                                    message: str) -> None:
    result = run_tool(ros_env, *args)
    assert result.returncode != 0
    assert message in result.stderr
    assert 'Traceback' not in result.stderr


def test_help_on_every_subcommand(ros_env: dict[str, str]) -> None:
    for command in ([], ['list'], ['info'], ['echo'], ['hz']):
        result = run_tool(ros_env, *command, '--help')
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith('usage: topic'), result.stdout
