#!/usr/bin/env bash
# Submit a Snakemake job script "to the cluster": start it detached and print its PID (the job
# id; setsid makes it a process group of its own, for cancel.sh). The job's exit code is
# written to $LOCAL_CLUSTER_DIR/<pid>.exit for status.sh.
set -euo pipefail
jobscript="$1"
dir="${LOCAL_CLUSTER_DIR:-.snakemake/local-cluster}"
mkdir -p "$dir"
log="$dir/$(basename "$jobscript").out"
setsid bash -c 'bash "$1"; echo $? > "$2/$$.exit"' local-cluster "$jobscript" "$dir" \
    > "$log" 2>&1 < /dev/null &
echo $!
