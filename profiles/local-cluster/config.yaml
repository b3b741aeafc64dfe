# Local stand-in for a cluster (tests/test_workflow.py, docs/workflow.md): the cluster-generic
# executor submits every non-local job through submit.sh, which starts the job script detached
# and prints its PID as the job id; status.sh reports running/success/failed for that PID.
# Paths here are relative to this folder (snakemake resolves them). Use with an absolute
# --profile path when running with --directory.
executor: cluster-generic
cluster-generic-submit-cmd: submit.sh
cluster-generic-status-cmd: status.sh
cluster-generic-cancel-cmd: cancel.sh
jobs: 2
seconds-between-status-checks: 1
max-status-checks-per-second: 10
latency-wait: 5
printshellcmds: true
