#!/usr/bin/env bash
# Status of a job started by submit.sh: success / failed once its exit code is written,
# running while the process lives (a process gone without an exit code has failed).
pid="$1"
dir="${LOCAL_CLUSTER_DIR:-.snakemake/local-cluster}"
if [ -f "$dir/$pid.exit" ]; then
    if [ "$(cat "$dir/$pid.exit")" = "0" ]; then echo success; else echo failed; fi
elif kill -0 "$pid" 2>/dev/null; then
    echo running
elif [ -f "$dir/$pid.exit" ]; then  # written between the two checks
    if [ "$(cat "$dir/$pid.exit")" = "0" ]; then echo success; else echo failed; fi
else
    echo failed
fi
