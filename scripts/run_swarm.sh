#!/usr/bin/env bash
# Run a distributed-learning experiment: one sim bridge process and one learner process
# per robot (or everything in one process with --in-process), then collect the results.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: scripts/run_swarm.sh [--robots N] [--config FILE] [--out DIR] [--seed S]
                            [--set key=value ...] [--engine ros|inprocess|batch]
                            [--in-process] [--resume DIR]
                            [--world sim|hardware] [--robots-file FILE] [--deploy FILE]
                            [--domain-id ID]

Without arguments: the limited-time adaptation of Di Mario & Martinoli (Robotica 2014)
Table II in simulation: 4 Khepera III robots in a 1 x 1 m arena, noise-resistant PSO,
Np = 24, Ni = 30, t_e = 20 s, one re-evaluation, w = 0.8, pw = nw = 2, Vmax = 20, ring
neighbourhood; then the final test of the best controller (40 runs of 20 s).

  --robots N        number of robots (overrides the config)
  --config FILE     experiment YAML (default configs/dimario_table2.yaml); see configs/
  --out DIR         run folder (default runs/<date>-<time>)
  --seed S          run seed (default from the config)
  --set key=value   override one setting, e.g. --set optimiser.algorithm=pso_ocba
                    --set learning.iterations=10 (repeatable; keys as in configs/*.yaml)
  --engine E        ros (default): the bridge and one learner process per robot over DDS;
                    inprocess: the PyBullet arena and all learners in one process, no DDS;
                    batch: the vectorised batch engine (numpy, no DDS, fastest), with
                    the final test of the best controller in PyBullet
  --in-process      the same as --engine inprocess
  --resume DIR      continue the run in DIR from its checkpoints (with --out: start a new
                    run folder from DIR's checkpoints, e.g. to hand over to --world hardware)
  --world W         sim (default) or hardware: one hw_bridge per robot from --robots-file
  --robots-file F   YAML list of robots for --world hardware (name, port, backend, calibration)
  --deploy FILE     run a best_controller.yaml on every robot, no learning, until Ctrl-C
                    (records: one 'deploy' line per evaluation window in robot_<k>.jsonl)
  --domain-id ID    ROS_DOMAIN_ID to use (default: a free one)
  -h, --help        this help

Prints one line per iteration (best and mean fitness estimate, sim time, real-time factor,
robots alive) and writes summary.json, robot_<k>.jsonl, fitness.png, best_controller.yaml
and checkpoints/ into the run folder. Exits 0 when learning and the final test are done.
EOF
}

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
config="$root/configs/dimario_table2.yaml"
out="" robots="" seed="" resume="" world="" robots_file="" deploy="" domain_id="${ROS_DOMAIN_ID:-}"
engine=ros
sets=()
while (($#)); do
  case "$1" in
    --robots) robots="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --set) sets+=("--set" "$2"); shift 2 ;;
    --engine) engine="$2"; shift 2 ;;
    --in-process) engine=inprocess; shift ;;
    --resume) resume="$2"; shift 2 ;;
    --world) world="$2"; shift 2 ;;
    --robots-file) robots_file="$2"; shift 2 ;;
    --deploy) deploy="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; shift 2 ;;
    --domain-id) domain_id="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run_swarm.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

case "$engine" in
  ros|inprocess|batch) ;;
  *) echo "run_swarm.sh: unknown engine '$engine' (ros, inprocess or batch)" >&2; exit 2 ;;
esac
if [[ "$engine" == batch && ( -n "$resume" || -n "$deploy" ) ]]; then
  echo "run_swarm.sh: the batch engine runs whole experiments; --resume and --deploy need --engine ros or inprocess" >&2
  exit 2
fi

if [[ ! -f "$root/.venv/bin/activate" || ! -f "$root/ros2_ws/install/setup.bash" ]]; then
  echo "run_swarm.sh: first run, setting up (scripts/setup.sh) ..."
  bash "$root/scripts/setup.sh"
fi
# shellcheck disable=SC1091
source "$root/scripts/env.sh"

resume_in_place=0
if [[ -n "$resume" && -z "$out" ]]; then
  out="$resume"
  resume_in_place=1
fi
[[ -n "$out" ]] || out="$root/runs/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

prep=(python -m swarm_pso_node.tools.run prepare --out "$out" --config "$config")
[[ -n "$robots" ]] && prep+=(--robots "$robots")
[[ -n "$seed" ]] && prep+=(--seed "$seed")
[[ -n "$world" ]] && prep+=(--world "$world")
[[ -n "$resume" ]] && prep+=(--resume "$resume")
((${#sets[@]})) && prep+=("${sets[@]}")
facts="$("${prep[@]}")" || exit 2
eval "$facts"   # ROBOTS WORLD ITERATIONS DIMENSION PARTICLES ALGORITHM
echo "run: $ALGORITHM, $ROBOTS robots, D = $DIMENSION, $PARTICLES particles, $ITERATIONS iterations -> $out"

start=$SECONDS
if [[ -n "$deploy" && "$engine" == inprocess ]]; then
  echo "run_swarm.sh: --deploy runs the nodes; it does not combine with --in-process" >&2; exit 2
fi
if [[ "$engine" != ros ]]; then
  [[ "$WORLD" == sim ]] || { echo "run_swarm.sh: --engine $engine simulates; --world $WORLD needs --engine ros" >&2; exit 2; }
  ip=(python -m swarm_pso_node.tools.run "$engine" "$out")
  [[ -n "$resume" ]] && ip+=(--resume)
  exec "${ip[@]}"
fi

# Isolation: one DDS domain per run unless given, and discovery on this machine only.
if [[ -z "$domain_id" ]]; then
  domain_id=$(python -m swarm_pso_node.tools.free_domain $$)
fi
export ROS_DOMAIN_ID="$domain_id"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
logs="$out/logs"
mkdir -p "$logs"

pids=()
learner_pids=()
cleanup() {
  local code=$?
  trap - EXIT INT TERM
  # SIGTERM, not SIGINT: background jobs of a non-interactive shell start with SIGINT ignored.
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    local any=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && any=1; done
    ((any)) || break
    sleep 0.3
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  exit "$code"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

install="$root/ros2_ws/install"
if [[ "$WORLD" == sim ]]; then
  "$install/sim_bridge/lib/sim_bridge/bridge" --ros-args --params-file "$out/params/bridge.yaml" \
    >"$logs/bridge.log" 2>&1 &
  pids+=($!)
  echo "bridge pid $! (log $logs/bridge.log), ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
else
  [[ -n "$robots_file" ]] || { echo "run_swarm.sh: --world hardware needs --robots-file" >&2; exit 2; }
  while read -r name cmd; do
    # shellcheck disable=SC2086
    "$install/hw_bridge/lib/hw_bridge/hw_bridge" --ros-args -r __ns:=/"$name" $cmd \
      >"$logs/hw_bridge_$name.log" 2>&1 &
    pids+=($!)
    echo "hw_bridge $name pid $!"
  done < <(python -m hw_bridge.robots_file "$robots_file" --robots "$ROBOTS")
fi

resume_flag=false
[[ -n "$resume" ]] && resume_flag=true
for ((k = 0; k < ROBOTS; k++)); do
  extra=()
  [[ "$WORLD" == sim ]] && extra+=(-p use_sim_time:=true)
  [[ -n "$deploy" ]] && extra+=(-p "deploy_controller:=$deploy")
  "$install/swarm_pso_node/lib/swarm_pso_node/learner" --ros-args -r __ns:=/robot_$k \
    --params-file "$out/params/learner.yaml" -p resume:=$resume_flag "${extra[@]}" \
    >"$logs/robot_$k.log" 2>&1 &
  pids+=($!)
  learner_pids+=($!)
done
echo "learner pids ${learner_pids[*]} (logs $logs/robot_<k>.log)"
echo "$$ ${pids[*]}" >"$out/pids"

python -m swarm_pso_node.tools.run monitor "$out" --pids "$(IFS=,; echo "${learner_pids[*]}")" &
monitor_pid=$!
pids+=("$monitor_pid")

: >"$out/exit_codes.txt"
for ((k = 0; k < ROBOTS; k++)); do
  set +e
  wait "${learner_pids[$k]}"
  code=$?
  set -e
  echo "robot_$k $code" >>"$out/exit_codes.txt"
  if ((code != 0)); then
    echo "robot_$k exited with code $code (see $logs/robot_$k.log)" >&2
  fi
done
wait "$monitor_pid" 2>/dev/null || true
python -m swarm_pso_node.tools.run collect "$out" --wall $((SECONDS - start)) \
  --exit-codes "$out/exit_codes.txt"
