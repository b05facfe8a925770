"""Print a ROS_DOMAIN_ID no other running swarm on this machine uses.

    python -m swarm_bringup.free_domain [OWNER_PID]        # claim one, print it
    python -m swarm_bringup.free_domain --release ID OWNER_PID

Each launcher claims an id by creating /tmp/swarm-domains/<id> holding its PID (the
argument, else the parent of this process); it releases the claim on exit, and an id
whose holder is dead is free again (a launcher killed with SIGKILL cannot release).
Claims and releases run under an exclusive lock of the registry, so two launchers never
get the same id and none removes another's fresh claim; a claim file is written complete
before it becomes visible (link of a finished temporary file).

Ids are DOMAIN_MIN..DOMAIN_MAX (215..230): Fast DDS uses UDP ports 7400 + 250 * id + 0..11
(+ 2 per participant), and for these ids all of them lie above Linux's ephemeral port
range 32768-60999 (an ephemeral port taken by any program would otherwise break
discovery at random) and below 65535 for up to ~200 participants per host. 0 (the
default) stays for interactive ROS sessions and 1..101 (ports below 32768) for the tests.
"""
from __future__ import annotations

import fcntl
import os
import random
import sys
import tempfile
from pathlib import Path

REGISTRY = Path('/tmp/swarm-domains')
DOMAIN_MIN, DOMAIN_MAX = 215, 230
EPHEMERAL = (32768, 60999)


def ports(domain: int, participants: int = 1) -> tuple[int, int]:
    """Lowest and highest UDP port Fast DDS uses in ``domain`` for that many participants."""
    base = 7400 + 250 * domain
    return base, base + 11 + 2 * max(participants - 1, 0)


def _holder_alive(path: Path) -> bool:
    try:
        pid = int(path.read_text().strip())
        os.kill(pid, 0)
        return True
    except PermissionError:
        return True                       # someone else's live process
    except (OSError, ValueError):
        return False


class _Locked:
    def __enter__(self) -> None:
        REGISTRY.mkdir(parents=True, exist_ok=True)
        self._f = open(REGISTRY / '.lock', 'w')
        fcntl.flock(self._f, fcntl.LOCK_EX)

    def __exit__(self, *exc: object) -> None:
        fcntl.flock(self._f, fcntl.LOCK_UN)
        self._f.close()


def claim(owner_pid: int, rng: random.Random) -> int:
    ids = list(range(DOMAIN_MIN, DOMAIN_MAX + 1))
    rng.shuffle(ids)
    with _Locked():
        for i in ids:
            path = REGISTRY / str(i)
            if path.exists():
                if _holder_alive(path):
                    continue
                path.unlink(missing_ok=True)       # a dead holder's claim (under the lock)
            fd, tmp = tempfile.mkstemp(dir=REGISTRY, prefix=f'.{i}.')
            try:
                with os.fdopen(fd, 'w') as f:
                    f.write(str(owner_pid))
                os.link(tmp, path)                 # atomic: fails if the id was taken
            except FileExistsError:
                continue
            finally:
                os.unlink(tmp)
            return i
    raise RuntimeError(f'no free ROS_DOMAIN_ID in {DOMAIN_MIN}..{DOMAIN_MAX}')


def release(domain: int, owner_pid: int) -> bool:
    """Remove the claim of ``domain`` if ``owner_pid`` holds it."""
    path = REGISTRY / str(domain)
    with _Locked():
        try:
            if int(path.read_text().strip()) != owner_pid:
                return False
        except (OSError, ValueError):
            return False
        path.unlink(missing_ok=True)
        return True


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ['--release']:
        if len(args) != 3:
            print('usage: free_domain --release ID OWNER_PID', file=sys.stderr)
            return 2
        release(int(args[1]), int(args[2]))
        return 0
    owner = int(args[0]) if args else os.getppid()
    try:
        print(claim(owner, random.Random()))
    except RuntimeError as exc:
        print(f'free_domain: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
