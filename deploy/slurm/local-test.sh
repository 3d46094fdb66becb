#!/usr/bin/env bash
# The sharded runs on a real Slurm: a one-node cluster (Debian's slurmctld, slurmd and munge,
# started as root without systemd), then, through deploy/slurm/submit.sh, job arrays and their
# merges with --dependency=afterok:
#   * a Table I slice (shm-sim rocksample, 5x5, 5D, 8 trials) as 8 tasks: the merged
#     episodes.jsonl byte-identical to the unsharded run's, and its episodes equal to the
#     committed results/rocksample/raw.json's;
#   * a frontier slice (RS(7,8), SHM, 3 budgets) as 3 tasks: points.jsonl byte-identical to the
#     unsharded run's;
#   * a 200-injection slice of the ext78 campaign (Cortex-M4F) as 8 tasks, one of them requeued
#     (scontrol requeue) while it runs: the merged injections.csv byte-identical to the first
#     200 rows of the committed results/fault-campaign/ext78/injections.csv (which `fault-campaign
#     --check` requires equal to an unsharded re-run).
#
# The cluster lives in a network namespace of its own (unshare --net: its loopback, and a veth
# pair without a route so that getaddrinfo's AI_ADDRCONFIG finds an address), so nothing it
# listens on is reachable from outside; its daemons are stopped by their process ids when the
# script ends, whether it passes or fails, and its folder is removed.
#
#   bash deploy/slurm/local-test.sh        (as root; called by .ci/run)
#   needs: slurmctld slurmd slurm-client munge iproute2 parallel, the release binaries of shm-sim and
#   fault-campaign, QEMU for the campaign (qemu-system-arm)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
if [ "${SHM_SLURM_NETNS:-}" != 1 ]; then
  [ "$(id -u)" = 0 ] || { echo "local-test.sh: run as root (it starts slurmctld, slurmd, munged)"; exit 1; }
  for c in slurmctld slurmd munged sbatch squeue scontrol unshare ip parallel; do
    command -v "$c" >/dev/null || { echo "local-test.sh: $c not found (apt-get install -y slurmctld slurmd slurm-client munge iproute2 parallel)"; exit 1; }
  done
  exec env SHM_SLURM_NETNS=1 unshare --net bash "$0" "$@"
fi
t0=$(date +%s)
say() { echo "-- $* ($(( $(date +%s) - t0 )) s)"; }
d="$(mktemp -d /tmp/shm-slurm.XXXXXX)"
stop() {
  st=$?
  for p in slurmd slurmctld munged; do
    if [ -f "$d/$p.pid" ]; then
      pid=$(cat "$d/$p.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
  done
  if [ "$st" != 0 ]; then
    echo "local-test.sh failed ($st); the cluster's logs:"
    tail -n 20 "$d"/log/*.log 2>/dev/null || true
    for f in "$d"/runs/*/logs/*.log; do [ -f "$f" ] && { echo "== $f"; tail -n 20 "$f"; }; done
  fi
  [ -n "${SHM_SLURM_KEEP_LOG:-}" ] && cp "$d/log/slurmctld.log" "$SHM_SLURM_KEEP_LOG"
  rm -rf "$d"
  exit "$st"
}
trap stop EXIT
mkdir -p "$d/state" "$d/spool" "$d/log" "$d/runs"

say "network namespace: loopback only"
ip link set lo up
ip link add shm0 type veth peer name shm1
ip addr add 10.254.0.1/32 dev shm0
ip link set shm0 up
ip link set shm1 up

say "munge, slurmctld, slurmd"
dd if=/dev/urandom of="$d/munge.key" bs=1024 count=1 status=none
chmod 400 "$d/munge.key"
munged --socket="$d/munge.sock" --key-file="$d/munge.key" --pid-file="$d/munged.pid" \
  --log-file="$d/log/munged.log" --seed-file="$d/munge.seed" -f
host="$(hostname -s)"
cpus="$(nproc)"
cat > "$d/slurm.conf" <<EOC
ClusterName=shm
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
AuthInfo=socket=$d/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# A test cluster: schedule every second (the defaults, 60 s and 30 s, leave a requeued task
# waiting for the next pass).
SchedulerParameters=sched_interval=1,bf_interval=1
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
JobRequeue=1
MinJobAge=300
NodeName=shmnode NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=shmnode Default=YES MaxTime=INFINITE State=UP
EOC
export SLURM_CONF="$d/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N shmnode
for _ in $(seq 1 50); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 0.2; done
sinfo

sim="$root/target/release/shm-sim"
fc="$root/target/release/fault-campaign"
[ -x "$sim" ] && [ -x "$fc" ] || cargo build -q --release -p host-sim -p fault-campaign
export SHM_SIM="$sim" FAULT_CAMPAIGN="$fc"

# Waits until none of the jobs $@ is queued or running; fails if one did not complete.
wait_jobs() {
  for _ in $(seq 1 1200); do
    [ -z "$(squeue -h -j "$(IFS=,; echo "$*")" 2>/dev/null)" ] && break
    if squeue -h -j "$(IFS=,; echo "$*")" -o '%r' 2>/dev/null | grep -q DependencyNeverSatisfied; then
      echo "a task failed: the merge's dependency can never be satisfied"; squeue; exit 1
    fi
    sleep 0.5
  done
  for j in "$@"; do
    st=$(scontrol show job "$j" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort -u)
    if grep -qv 'JobState=COMPLETED' <<< "$st"; then echo "job $j: $st"; exit 1; fi
  done
}

say "Table I slice: 8 tasks and the merge"
study=(--maps 5x5 --dims 5 --trials 8)
read -r a m < <(deploy/slurm/submit.sh study 8 "$d/runs/study" -- "${study[@]}" --threads 1)
"$sim" rocksample "${study[@]}" --threads "$cpus" --out "$d/runs/study-whole" > /dev/null
wait_jobs "$a" "$m"
cmp "$d/runs/study/merged/episodes.jsonl" "$d/runs/study-whole/episodes.jsonl"
python3 - "$d/runs/study/merged/episodes.jsonl" results/rocksample/raw.json <<'EOP'
import json, sys
merged = [json.loads(l) for l in open(sys.argv[1])]
committed = json.load(open(sys.argv[2]))["records"]
timing = ("plan_seconds", "max_step_seconds", "cpu_seconds")
def strip(r): return {k: v for k, v in r.items() if k not in timing}
want = [strip(r) for r in committed if r["map"] == "5x5" and r["dim"] == 5 and r["trial"] < 8]
got = [strip(r) for r in merged]
key = lambda r: (r["trial"], r["planner"])
assert sorted(got, key=key) == sorted(want, key=key), "the merged episodes differ from the committed Table I's"
print(f"   {len(got)} episodes: merged == unsharded (bytes) == committed results/rocksample/raw.json (values)")
EOP

say "the same Table I slice with GNU parallel (the one-machine fallback): 4 shards, 2 at a time"
deploy/slurm/parallel.sh study 4 2 "$d/runs/study-parallel" -- "${study[@]}" --threads 1 > /dev/null
cmp "$d/runs/study-parallel/merged/episodes.jsonl" "$d/runs/study-whole/episodes.jsonl"
echo "   merged == unsharded (bytes)"

say "frontier slice: 3 tasks and the merge"
sweep=(--problems rs78 --planners shm --sims 100,200,400 --trials 8 --threads 1)
read -r a m < <(deploy/slurm/submit.sh frontier 3 "$d/runs/frontier" -- "${sweep[@]}")
"$sim" frontier "${sweep[@]}" --out "$d/runs/frontier-whole" > /dev/null
wait_jobs "$a" "$m"
cmp "$d/runs/frontier/merged/points.jsonl" "$d/runs/frontier-whole/points.jsonl"
echo "   $(wc -l < "$d/runs/frontier/merged/points.jsonl") points: merged == unsharded (bytes)"

say "campaign slice: 200 injections of ext78 as 8 tasks, task 3 requeued while it runs"
# The firmware, built once (the tasks run with --no-build).
"$fc" --config ext78 --injections 1 --skip-cost --out "$d/runs/warm" > /dev/null 2>&1
read -r a m < <(deploy/slurm/submit.sh campaign 8 "$d/runs/campaign" -- --config ext78 --injections 200 --jobs 1)
partial="$d/runs/campaign/shards/shard-3-of-8.shard.partial"
requeued=0
for _ in $(seq 1 600); do
  if [ -f "$partial" ] && [ "$(wc -l < "$partial")" -ge 3 ]; then
    scontrol requeue "${a}_3"
    # Slurm holds a requeued job for 120 s (its BeginTime); a test need not wait.
    for _ in $(seq 1 100); do squeue -h -j "${a}_3" -o %T | grep -q PENDING && break; sleep 0.1; done
    scontrol update JobId="${a}_3" StartTime=now
    requeued=1
    break
  fi
  sleep 0.2
done
[ "$requeued" = 1 ] || { echo "task 3 never ran long enough to be requeued"; exit 1; }
echo "   task 3 requeued after $(( $(wc -l < "$partial") - 1 )) of its rows"
wait_jobs "$a" "$m"
head -n 201 results/fault-campaign/ext78/injections.csv | cmp - "$d/runs/campaign/merged/injections.csv"
"$fc" --merge "$d/runs/campaign/shards" --status | tail -n 1
echo "   200 rows: merged (one task requeued) == the committed campaign's rows 0-199 (bytes)"
say "done"
