#!/usr/bin/env bash
# A fretting map swept through a Slurm cluster: starts a one-node Slurm on this machine
# from Debian's packages (slurm-wlm, munge; root, apt-get), installs dask-jobqueue into
# the package's venv (python/.venv, made by python/run-tests.sh), sweeps a 2 x 2 map of
# the half-space fretting-wear scene (3 cycles) over mu and the indentation through
# dask_jobqueue.SLURMCluster (each worker a Slurm job) and compares every row with the
# same runs made serially in this process; prints whether it ran and how long it took,
# then stops the daemons. Not in the test command (it starts system daemons).
#   bash python/slurm/one_node.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=python/.venv
[ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import fretting" 2>/dev/null \
  || { echo "one_node.sh: run bash python/run-tests.sh first (it builds the package into $venv)"; exit 1; }
command -v slurmctld >/dev/null || (apt-get update -qq && apt-get install -y -qq slurm-wlm munge >/dev/null)
"$venv/bin/python" -c "import dask_jobqueue" 2>/dev/null || "$venv/bin/pip" install -q "dask-jobqueue==0.9.0"

work=$(mktemp -d /tmp/fretting_slurm.XXXX)
cpus=$(nproc)
host=$(hostname -s)
# The node's memory for Slurm (MB), what the workers' jobs ask for counted against it.
memory=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
mkdir -p "$work/spool" "$work/state" /run/munge /var/log/munge /etc/munge
# One node, this one, with its cores; no accounting; jobs as the calling user.
cat > "$work/slurm.conf" <<EOF
ClusterName=fretting
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf
[ -s /etc/munge/munge.key ] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; chmod 400 /etc/munge/munge.key; }
chown -R munge:munge /etc/munge /run/munge /var/log/munge 2>/dev/null || true
pgrep -x munged >/dev/null || su -s /bin/sh munge -c munged 2>/dev/null || munged --force
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
stop() { scontrol shutdown >/dev/null 2>&1 || true; sleep 1; pkill -f "$SLURM_CONF" 2>/dev/null || true; }
trap stop EXIT
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo

SLURM_CONF=$SLURM_CONF "$venv/bin/python" - "$work" <<'EOF'
import os, sys, time
import fretting
from dask.distributed import Client
from dask_jobqueue import SLURMCluster

work = sys.argv[1]
path = "examples/scenes/halfspace_fretting_wear.toml"
scene = fretting.load_scene(path)
scene["program"][1]["repeat"] = 3
scene["output"] = {"every": 3}
grid = {"contact.mu": [0.1, 0.8], "program[0].indentation": [4e-5, 7e-5]}
t0 = time.time()
cluster = SLURMCluster(cores=1, processes=1, memory="2GB", walltime="00:20:00", queue="debug",
                       log_directory=work, job_extra_directives=[f"--chdir={os.getcwd()}"])
cluster.scale(jobs=2)
client = Client(cluster)
client.wait_for_workers(2, timeout=300)
started = time.time() - t0
t1 = time.time()
table = fretting.sweep(scene, grid, client=client, out=os.path.join(work, "map"))
swept = time.time() - t1
client.close()
cluster.close()
# The same runs in this process, one by one.
base = os.path.dirname(os.path.abspath(path))
t2 = time.time()
serial = [fretting.maps.one_run(scene, base, params, os.path.join(work, f"serial_{i}"))
          for i, params in enumerate(fretting.maps.runs(grid))]
alone = time.time() - t2
same = all(row[c] == last[c] for (_, row), last in zip(table.iterrows(), serial)
           for c in fretting.maps.REPORTED)
print(table[["contact.mu", "program[0].indentation", "regime", "worn_volume_m3"]].to_string())
print(f"Slurm sweep: {len(table)} runs on 2 Slurm jobs; workers up in {started:.1f} s, "
      f"sweep {swept:.1f} s (the same runs one by one in this process: {alone:.1f} s); "
      f"every row equal to the serial runs: {same}")
sys.exit(0 if same else 1)
EOF
