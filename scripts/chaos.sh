#!/usr/bin/env bash
# Fault scenarios against run_swarm.sh; prints scenario | outcome | iterations lost |
# records lost/duplicated | time to recover.
set -euo pipefail

usage() {
  cat <<'EOF_USAGE'
usage: scripts/chaos.sh [SCENARIO ...] [--out DIR] [--iterations N] [--json]

Runs each scenario (default: all) as a real multi-process run of configs/smoke.yaml with
N iterations (default 60), injects one fault, and prints a table:
scenario | outcome | iterations lost | records lost/duplicated | time to recover.

scenarios:
  baseline            no fault (the reference run time)
  bridge_kill         SIGKILL the bridge mid-run: the launcher must exit non-zero with an
                      incomplete summary and a --resume hint; the resume must finish
                      without lost or doubled records (time: kill -> launcher exit)
  learner_restart     SIGKILL robot_1 and restart it with its own command line: it must
                      resume, never record an iteration twice, and the summary must show
                      the restart (time: kill -> its next record)
  corrupt_checkpoint  interrupt a run, corrupt robot_1's checkpoint, --resume: non-zero
                      exit naming the corrupt checkpoint (time: resume -> exit)
  freeze              SIGSTOP robot_1 for 10 s, then SIGCONT (the run time is the measure)
  flood               35k msg/s of valid-looking /swarm/pbest from an outside process
                      (CHAOS_FLOOD_RATE overrides); run time vs baseline, nothing stale
  disk_full           robot_0.jsonl on /dev/full: one line naming it, non-zero, no traceback

Uses ROS_DOMAIN_ID if set (else the launcher picks a free one) and discovery on
localhost only. Exit code 0 when every scenario met its expectation, else 1.
EOF_USAGE
}
for arg in "$@"; do
  case "$arg" in -h|--help) usage; exit 0 ;; esac
done
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
exec python "$root/scripts/chaos.py" "$@"
