#!/usr/bin/env bash
# Fault scenarios against run_swarm.sh; prints scenario | outcome | iterations lost |
# records lost/duplicated | time to recover.
set -euo pipefail

usage() {
  cat <<'EOF_USAGE'
usage: scripts/chaos.sh [SCENARIO ...] [--out DIR] [--iterations N] [--seed S]
                        [--ns-iterations N] [--json]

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
  kill_sim_bridge     SIGKILL the sim bridge at a random moment, judged as bridge_kill
  kill_learner        SIGKILL a random learner at a random moment of the run's first half
                      and restart it with its command line (compose's restart): it
                      resumes and rejoins, nothing lost or doubled
  kill_hw_bridge      hardware world on fake robots (hw_bridge/fake_robot.py, Khepera III
                      on ptys) with a tracker stand-in -> pose_adapter: SIGKILL a random
                      robot's hw_bridge at a random moment, restart it: the run finishes
                      with every record (time: kill -> that robot's next record)
  kill_pose_adapter   the same rig, SIGKILL the pose adapter at a random moment, restart
                      it (time: kill -> /tracking/poses again)
  netns               multi-host run (needs root): the sim bridge in a network namespace,
                      each learner in its own, joined by a Linux bridge, 10.200.0.0/24
                      inside those namespaces only, DDS discovery by multicast over it
  netns_partition     the same, robot_1's link down for 10 s mid-run
                      (time: link back -> robot_1's next record)
  netns_lossy         the same, 20 % of robot_1's packets dropped each way (tc netem if the
                      kernel has it, else iptables' statistic match; the row says which
                      and how many packets were dropped)

Random moments and victims come from --seed (printed; drawn when not given): a moment
is "after robot_0's n-th record + up to 0.3 s", n uniform over the run (0: start-up).
Namespaces, links and rules made by a scenario are removed when it ends, whatever happens.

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
